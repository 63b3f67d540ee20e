commit: abde46c
clean: true
date: '2026-12-22'
command: python recipes/projection_error.py --out docs/projection
seeds: []
config: {}
depends_on:
- asvrl/perception
- asvrl/envs/twin
- recipes/projection_error.py
files:
- docs/projection/projection_error.csv
- docs/projection/projection_error_twin.csv
- docs/projection/projection_error.png
wall_s: 17.2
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
