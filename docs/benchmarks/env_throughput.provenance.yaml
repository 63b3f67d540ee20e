commit: 2c534d4
clean: true
date: '2026-12-22'
command: python benchmarks/env_throughput.py --num-envs 4096 --threads 2 --actions
  random steer --steps 200 --no-gym --vec-csv docs/benchmarks/env_throughput.csv
seeds: []
config: {}
depends_on:
- asvrl/envs
- asvrl/transforms
- asvrl/gym_envs
- benchmarks/env_throughput.py
files:
- docs/benchmarks/env_throughput.csv
wall_s: 34.9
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
