commit: 6ad5c22
clean: true
date: '2026-12-23'
command: python recipes/train_ppo.py --condition train-current-bow --threads 1 --iterations
  120 --no-progress --out runs/reproduce/current_bow; python recipes/train_ppo.py
  --condition train-current-bow --features los --threads 1 --iterations 120 --no-progress
  --out runs/reproduce/current_bow_los; python recipes/flow_study.py --group bow runs/reproduce/current_bow/policy.pt
  --group bow+los runs/reproduce/current_bow_los/policy.pt --group course docs/flow/training/seed0/policy.pt
  --named 01-Ideal --stages 1 --no-progress --out docs/flow_ablation
seeds:
- 0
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
- :(exclude)asvrl/deploy/hil
- :(exclude)asvrl/deploy/runtime.py
- asvrl/evaluation/flow.py
- recipes/flow_study.py
files:
- docs/flow_ablation/rows.csv
- docs/flow_ablation/summary.csv
wall_s: 692.0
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
