commit: abde46c
clean: true
date: '2026-12-22'
command: python recipes/sb3_ppo.py --condition train --total-steps 2000000 --eval-every
  500000 --threads 1 --out docs/sb3_ppo
seeds:
- 0
config: {}
depends_on:
- asvrl/gym_envs
- asvrl/envs
- asvrl/transforms
- asvrl/deploy
- recipes/sb3_ppo.py
files:
- docs/sb3_ppo/progress.csv
- docs/sb3_ppo/summary.json
wall_s: 462.1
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
