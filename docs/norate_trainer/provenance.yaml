commit: '3454649'
clean: true
date: '2026-12-22'
command: python recipes/norate_trainer.py --trainer rsl_rl --seeds 0 1 --out docs/norate_trainer;
  python recipes/norate_trainer.py --trainer asvrl --seeds 0 1 --out docs/norate_trainer
seeds:
- 0
- 1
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
- benchmarks/time_to_policy.py
- benchmarks/train_vs_rsl_rl.py
- recipes/norate_trainer.py
files:
- docs/norate_trainer/rows.csv
wall_s: 1250.0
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
