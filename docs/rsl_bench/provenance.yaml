commit: 8dce04e
clean: true
date: '2026-12-22'
command: python benchmarks/train_vs_rsl_rl.py --iterations 30 --eval-every 10 --backward
  autograd tall tall-reorder --update-rounds 8 --out docs/rsl_bench
seeds:
- 0
config: {}
depends_on:
- asvrl/training
- asvrl/envs
- asvrl/transforms
- asvrl/spec
- asvrl/nn.py
- benchmarks/train_vs_rsl_rl.py
files:
- docs/rsl_bench/summary.csv
- docs/rsl_bench/update_ab.csv
wall_s: 370.6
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
