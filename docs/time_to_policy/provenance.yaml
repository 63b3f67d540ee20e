commit: 6c7419b
clean: true
date: '2026-12-23'
command: python benchmarks/time_to_policy.py --trainer asvrl rsl_rl --preset paper
  --seeds 0 1 2 3 4 --eval-every 5 --threads 2 --out docs/time_to_policy; python benchmarks/time_to_policy.py
  --trainer asvrl --preset paper --grad-clip per_network --tag paper-per-network --seeds
  0 1 2 3 4 --eval-every 5 --threads 2 --out docs/time_to_policy; python benchmarks/time_to_policy.py
  --trainer asvrl --preset fast --seeds 0 1 2 3 4 --eval-every 10 --no-stop-at-solve
  --threads 2 --out docs/time_to_policy
seeds:
- 0
- 1
- 2
- 3
- 4
config: {}
depends_on:
- asvrl/training
- asvrl/envs
- asvrl/transforms
- asvrl/spec
- asvrl/nn.py
- asvrl/evaluation
- asvrl/envs
- asvrl/transforms
- asvrl/spec
- asvrl/perception
- asvrl/deploy
- :(exclude)asvrl/evaluation/flow.py
- :(exclude)asvrl/deploy/hil
- :(exclude)asvrl/deploy/runtime.py
- benchmarks/time_to_policy.py
- benchmarks/train_vs_rsl_rl.py
files:
- docs/time_to_policy/runs.csv
- docs/time_to_policy/curves.csv
- docs/time_to_policy/time_to_policy.png
wall_s: 2044.1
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
