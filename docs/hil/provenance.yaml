commit: b5a903c
clean: true
date: '2026-12-23'
command: python recipes/hil.py --policy runs/reproduce/sweep_results/trials/rate_limited-seed0/policy.pt
  --speedup 4 --seed 0 --out docs/hil/seed0; python recipes/hil.py --policy runs/reproduce/sweep_results/trials/rate_limited-seed1/policy.pt
  --speedup 4 --seed 1 --out docs/hil/seed1; python recipes/hil.py --policy runs/reproduce/sweep_results/trials/rate_limited-seed2/policy.pt
  --speedup 4 --seed 2 --out docs/hil/seed2; python recipes/hil.py --policy runs/reproduce/sweep_results/trials/rate_limited-seed3/policy.pt
  --speedup 4 --seed 3 --out docs/hil/seed3; python recipes/hil.py --policy runs/reproduce/sweep_results/trials/rate_limited-seed4/policy.pt
  --speedup 4 --seed 4 --out docs/hil/seed4
seeds:
- 0
- 1
- 2
- 3
- 4
config: {}
depends_on:
- asvrl/deploy
- asvrl/integration
- asvrl/envs/twin
- asvrl/cli/hil.py
- recipes/hil.py
files:
- docs/hil/seed0/hil.csv
- docs/hil/seed1/hil.csv
- docs/hil/seed2/hil.csv
- docs/hil/seed3/hil.csv
- docs/hil/seed4/hil.csv
wall_s: 1811.7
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
  platform: Linux-6.18.44-fc-v5701-x86_64-with-glibc2.36
