commit: abde46c
clean: true
date: '2026-12-22'
command: python recipes/sysid_validation.py --out docs/sysid; python recipes/sysid_validation.py
  --out docs/sysid_weather --weather
seeds:
- 0
config: {}
depends_on:
- asvrl/sysid
- asvrl/envs
- asvrl/spec
- recipes/sysid_validation.py
files:
- docs/sysid/sysid_parameters.csv
- docs/sysid/sysid_prediction_error.csv
- docs/sysid_weather/sysid_parameters.csv
- docs/sysid_weather/sysid_prediction_error.csv
wall_s: 212.7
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
