commit: '2236910'
clean: true
date: '2026-12-22'
command: python benchmarks/env_throughput.py --gym-only --gym-conditions all --csv
  docs/benchmarks/gym_single_env.csv
seeds: []
config: {}
depends_on:
- asvrl/gym_envs
- asvrl/envs
- asvrl/transforms
- benchmarks/env_throughput.py
files:
- docs/benchmarks/gym_single_env.csv
wall_s: 57.8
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
