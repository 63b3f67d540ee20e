commit: 99f3049
clean: true
date: '2026-12-22'
command: python recipes/tour_bound.py --policy runs/reproduce/sweep_results/trials/rate_limited-seed0/policy.pt
  --seeds 0 1 2 3 4 --out docs/tour_bound
seeds:
- 0
- 1
- 2
- 3
- 4
config: {}
depends_on:
- asvrl/integration
- asvrl/evaluation
- asvrl/envs
- asvrl/transforms
- asvrl/spec
- asvrl/perception
- asvrl/deploy
- recipes/tour_bound.py
files:
- docs/tour_bound/bound.csv
- docs/tour_bound/fit.csv
- docs/tour_bound/report.md
wall_s: 11.7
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
