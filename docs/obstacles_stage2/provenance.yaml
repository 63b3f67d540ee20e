commit: 8c1d789
clean: true
date: '2026-12-24'
command: python recipes/obstacle_stage2.py --policies runs/reproduce/obstacles --seeds
  0 1 2 3 4 --layouts 8 --threads 1 --out docs/obstacles_stage2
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
- recipes/obstacle_stage2.py
- :(exclude)asvrl/evaluation/flow.py
- :(exclude)asvrl/evaluation/validation.py
- :(exclude)asvrl/training/validation.py
files:
- docs/obstacles_stage2/rows.csv
wall_s: 741.3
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
