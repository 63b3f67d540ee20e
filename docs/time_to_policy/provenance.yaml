commit: 408ac15
clean: true
date: '2026-12-18'
command: python benchmarks/time_to_policy.py --trainer asvrl rsl_rl --preset paper
  --seeds 0 1 2 3 4 --eval-every 5 --threads 2; python benchmarks/time_to_policy.py
  --preset fast --seeds 0 1 2 3 4 --eval-every 10 --no-stop-at-solve --threads 2
seeds:
- 0
- 1
- 2
- 3
- 4
config:
  condition: train-authors
  presets:
    paper: {}
    fast:
      num_envs: 512
      steps_per_env: 32
      epochs: 4
      minibatches: 2
      lr: 0.001
      iterations: 300
      compile: false
depends_on:
- asvrl/training
- asvrl/envs
- asvrl/transforms
- benchmarks/time_to_policy.py
- benchmarks/train_vs_rsl_rl.py
files:
- docs/time_to_policy/runs.csv
- docs/time_to_policy/curves.csv
- docs/time_to_policy/time_to_policy.png
wall_s: 1119.6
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
  cpu: Intel(R) Xeon(R) Processor
  platform: Linux-6.18.44-fc-v3296-x86_64-with-glibc2.36
note: run on the working tree that 408ac15 then committed (its files under depends_on
  unchanged since the run)
