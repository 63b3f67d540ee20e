commit: 0129294
clean: true
date: '2026-12-24'
command: python recipes/hil_hostile.py --out docs/hil_hostile.json
seeds: []
config: {}
depends_on:
- asvrl/deploy
- asvrl/integration
- recipes/hil_hostile.py
files:
- docs/hil_hostile.json
wall_s: 161.3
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
