commit: 4a17924
clean: true
date: '2026-12-18'
command: python recipes/sb3_ppo.py --condition train --total-steps 2000000 --eval-every
  500000 --threads 1 --out runs/sb3
seeds:
- 0
config:
  num_envs: 16
  n_steps: 256
  batch_size: 1024
  n_epochs: 5
  learning_rate: 0.001
depends_on:
- asvrl/gym_envs
- asvrl/envs
- asvrl/transforms
- asvrl/deploy/adapters.py
- recipes/sb3_ppo.py
files:
- docs/sb3_ppo/progress.csv
- docs/sb3_ppo/summary.json
wall_s: 273.5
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
note: the code as committed at this commit; the working tree differed only in RESULTS.md,
  README.md and recipes/results.py
