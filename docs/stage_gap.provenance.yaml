commit: abde46c
clean: true
date: '2026-12-22'
command: python recipes/stage_gap.py --out docs/stage_gap.csv --step-responses docs/step_responses.csv
seeds:
- 0
- 1
- 2
config: {}
depends_on:
- asvrl/envs
- asvrl/spec
- recipes/stage_gap.py
files:
- docs/stage_gap.csv
- docs/step_responses.csv
wall_s: 86.9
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
