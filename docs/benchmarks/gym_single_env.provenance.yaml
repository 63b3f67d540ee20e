commit: 408ac15
clean: true
date: '2026-12-18'
command: python benchmarks/env_throughput.py --gym-only --gym-conditions <every registered
  condition> --csv docs/benchmarks/gym_single_env.csv
seeds: []
config:
  threads: 1
  steps: 3 x 3000 per condition, the best
depends_on:
- asvrl/gym_envs
- asvrl/envs
- asvrl/transforms
- benchmarks/env_throughput.py
files:
- docs/benchmarks/gym_single_env.csv
wall_s: 150.0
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
  cpu: Intel(R) Xeon(R) Processor
  platform: Linux-6.18.44-fc-v3296-x86_64-with-glibc2.36
note: the code as committed at 408ac15; the working tree differed only under docs/
  when this was recorded
