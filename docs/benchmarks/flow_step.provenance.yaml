commit: 3f81faa
clean: true
date: '2026-12-22'
command: python benchmarks/flow_step.py --csv docs/benchmarks/flow_step.csv
seeds: []
config: {}
depends_on:
- asvrl/envs
- asvrl/transforms
- asvrl/spec
- benchmarks/flow_step.py
files:
- docs/benchmarks/flow_step.csv
wall_s: 18.4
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
