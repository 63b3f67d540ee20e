commit: 99f3049
clean: true
date: '2026-12-22'
command: python recipes/twin_study.py --group rate_limited runs/reproduce/sweep_results/trials/rate_limited-seed*/policy.pt
  --conditions 01-Ideal --out docs/twin_sensitivity
seeds:
- 0
- 1
- 2
- 3
- 4
config: {}
depends_on:
- asvrl/evaluation
- asvrl/envs
- asvrl/transforms
- asvrl/spec
- asvrl/perception
- asvrl/deploy
- recipes/twin_study.py
files:
- docs/twin_sensitivity/rows.csv
- docs/twin_sensitivity/table.md
wall_s: 224.7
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
