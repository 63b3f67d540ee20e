commit: 4e6bbd4
clean: true
date: '2026-12-23'
command: python recipes/norate_screen.py --candidates baseline 200-its old-thrust
  as-ran rescale cog-walk heading speed-min-0 --seeds 0 1 --threads 1 --processes
  2 --work runs/reproduce/norate_screen --out docs/norate_screen; python recipes/norate_screen.py
  --candidates old-thrust --seeds 2 3 4 --threads 1 --processes 2 --work runs/reproduce/norate_screen
  --out docs/norate_screen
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
- :(exclude)asvrl/deploy/hil
- :(exclude)asvrl/deploy/runtime.py
- benchmarks/time_to_policy.py
- recipes/norate_trainer.py
- recipes/norate_screen.py
files:
- docs/norate_screen/rows.csv
wall_s: 5290.3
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
