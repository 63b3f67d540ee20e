commit: 2d57de1
clean: true
date: '2026-12-22'
command: python recipes/flow_study.py --group paper runs/reproduce/sweep_results/trials/rate_limited-seed*/policy.pt
  --group robust docs/flow/training/seed*/policy.pt --no-progress --out docs/flow
seeds:
- 0
- 1
- 2
- 3
- 4
config: {}
depends_on:
- asvrl/evaluation
- asvrl/envs
- asvrl/transforms
- asvrl/spec
- asvrl/perception
- asvrl/deploy
- asvrl/evaluation/flow.py
- recipes/flow_study.py
files:
- docs/flow/rows.csv
- docs/flow/summary.csv
- docs/flow/report.md
- docs/flow/flow_polar.png
wall_s: 1233.0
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
