commit: 2c534d4
clean: true
date: '2026-12-22'
command: python -m asvrl train --preset paper --seed 0 --no-progress --out docs/paper_run
seeds:
- 0
config: {}
depends_on:
- asvrl/training
- asvrl/envs
- asvrl/transforms
- asvrl/spec
- asvrl/nn.py
files:
- docs/paper_run/summary.json
- docs/paper_run/train_log.csv
- docs/paper_run/goal_progress.csv
- docs/paper_run/goals.csv
- docs/paper_run/learning_curve.png
- docs/paper_run/policy.pt
wall_s: 561.5
versions:
  asvrl: 0.1.0
  torch: 2.13.0+cpu
  torchrl: 0.14.1
  tensordict: 0.14.3
  numpy: 2.4.6
  gymnasium: 1.4.0
  rsl-rl-lib: 5.5.1
machine:
  cores: 2
  cpu: AMD EPYC
  platform: Linux-6.18.44-fc-v4990-x86_64-with-glibc2.36
