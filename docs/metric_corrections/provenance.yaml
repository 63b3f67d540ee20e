commit: fb48cdc
clean: true
date: '2026-12-22'
command: python recipes/compare_metric_versions.py --old-commit c50e485 --policy runs/reproduce/sweep_results/trials/rate_limited-seed0/policy.pt
  --out docs/metric_corrections/table.md
seeds:
- 0
config: {}
depends_on:
- asvrl/evaluation
- asvrl/envs
- asvrl/transforms
- asvrl/spec
- recipes/compare_metric_versions.py
files:
- docs/metric_corrections/table.md
wall_s: 33.3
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
