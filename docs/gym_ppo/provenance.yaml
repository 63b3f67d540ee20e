commit: 2c534d4
clean: true
date: '2026-12-22'
command: python recipes/gym_ppo.py --out docs/gym_ppo --num-envs 2048 --iterations
  150 --seed 0
seeds:
- 0
config: {}
depends_on:
- asvrl/gym_envs
- asvrl/envs
- asvrl/transforms
- recipes/gym_ppo.py
files:
- docs/gym_ppo/train_log.csv
wall_s: 264.4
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
