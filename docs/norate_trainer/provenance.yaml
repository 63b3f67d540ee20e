commit: f6ee7cc
clean: false
date: '2026-12-18'
command: python recipes/norate_trainer.py --trainer rsl_rl --seeds 0 1; python recipes/norate_trainer.py
  --trainer asvrl --seeds 0 1
seeds:
- 0
- 1
config:
  condition: train-authors-norate
  iterations: 120
  ppo: the paper's (PPOConfig defaults)
depends_on:
- asvrl/training
- asvrl/envs
- asvrl/transforms
- asvrl/evaluation
- benchmarks/time_to_policy.py
- benchmarks/train_vs_rsl_rl.py
- recipes/norate_trainer.py
files:
- docs/norate_trainer/rows.csv
wall_s: 793.2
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
note: ran on the working tree of a098371 plus recipes/norate_trainer.py, which f6ee7cc
  committed unchanged
