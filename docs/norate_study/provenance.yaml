commit: 99f3049
clean: true
date: '2026-12-22'
command: python recipes/twin_study.py --group no_rate_limit runs/reproduce/sweep_results/trials/no_rate_limit-seed*/policy.pt
  --group paper_dr runs/reproduce/sweep_results/trials/no_rate_limit_paperdr-seed*/policy.pt
  --out docs/norate_study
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
- docs/norate_study/rows.csv
- docs/norate_study/table.md
wall_s: 505.8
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
