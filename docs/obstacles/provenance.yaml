commit: ffb1544
clean: true
date: '2026-12-24'
command: python recipes/obstacle_study.py --seeds 0 1 2 3 4 --threads 2 --work runs/reproduce/obstacles
  --out docs/obstacles
seeds:
- 0
- 1
- 2
- 3
- 4
config: {}
depends_on:
- asvrl/training
- asvrl/envs
- asvrl/transforms
- asvrl/spec
- asvrl/nn.py
- asvrl/evaluation
- asvrl/geometry
- asvrl/baselines.py
- asvrl/deploy/export.py
- recipes/obstacle_study.py
files:
- docs/obstacles/rows.csv
- docs/obstacles/config.json
wall_s: 2759.5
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
  platform: Linux-6.18.44-fc-v5725-x86_64-with-glibc2.36
