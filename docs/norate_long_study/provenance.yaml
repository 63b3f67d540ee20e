commit: '2236910'
clean: true
date: '2026-12-22'
command: python -m asvrl train --condition train-authors-norate --iterations 300 --seed
  0 --out runs/reproduce/norate_long; python recipes/twin_study.py --group norate_300it
  runs/reproduce/norate_long/policy.pt --variants 'stage 1' 'stage 2 (default twin)'
  'stage 2, white sensor noise (pre-issue-11 model)' --out docs/norate_long_study
seeds:
- 0
config: {}
depends_on:
- asvrl/training
- asvrl/envs
- asvrl/transforms
- asvrl/spec
- asvrl/nn.py
- asvrl/evaluation
- asvrl/envs
- asvrl/transforms
- asvrl/spec
- asvrl/perception
- asvrl/deploy
- recipes/twin_study.py
files:
- docs/norate_long_study/rows.csv
- docs/norate_long_study/table.md
wall_s: 1125.2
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
