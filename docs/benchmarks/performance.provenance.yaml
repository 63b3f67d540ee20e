commit: 502a6d6
clean: true
date: '2026-12-23'
command: python benchmarks/performance_table.py --policy runs/reproduce/sweep_results/trials/rate_limited-seed0/policy.pt
  --norate-policy runs/reproduce/sweep_results/trials/no_rate_limit-seed0/policy.pt
  --csv docs/benchmarks/performance.csv
seeds: []
config: {}
depends_on:
- asvrl/deploy
- :(exclude)asvrl/deploy/hil
- asvrl/envs
- asvrl/transforms
- asvrl/training
- asvrl/perception
- asvrl/evaluation
- :(exclude)asvrl/evaluation/flow.py
- asvrl/integration
- benchmarks/performance_table.py
- benchmarks/policy_latency.py
- benchmarks/bundle_latency.py
- benchmarks/twin_speed.py
- benchmarks/transform_cost.py
- recipes/perception_benchmark.py
files:
- docs/benchmarks/performance.csv
wall_s: 219.7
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
