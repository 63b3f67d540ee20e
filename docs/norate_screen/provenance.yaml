commit: 9068e7d
clean: false
date: '2026-12-21'
command: python recipes/norate_screen.py --threads 1 --candidates old-thrust as-ran
  rescale 200-its --out runs/norate_screen/a (stopped before 200-its); python recipes/norate_screen.py
  --threads 1 --candidates old-thrust --seeds 2 3 4 --out runs/norate_screen/a; python
  recipes/norate_screen.py --threads 1 --candidates baseline cog-walk heading speed-min-0
  --out runs/norate_screen/b; python recipes/norate_screen.py --threads 1 --candidates
  200-its --seeds 0 --out runs/norate_screen/c; python recipes/norate_screen.py --threads
  1 --candidates 200-its --seeds 1 --out runs/norate_screen/d
seeds:
- 0
- 1
- 2
- 3
- 4
config:
  base: train-authors-norate
  ppo: the paper's (PPOConfig defaults)
  iterations: '120 (200-its: 200)'
  seeds: 0, 1 per candidate; old-thrust 0-4
  threads: 1
  evaluation: 15 paper goals, 03 and 04, both stages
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
- benchmarks/time_to_policy.py
- recipes/norate_trainer.py
- recipes/norate_screen.py
files:
- docs/norate_screen/rows.csv
- docs/norate_screen/policies/as-ran-seed0.pt
- docs/norate_screen/policies/as-ran-seed1.pt
- docs/norate_screen/policies/old-thrust-seed0.pt
- docs/norate_screen/policies/old-thrust-seed1.pt
- docs/norate_screen/policies/old-thrust-seed2.pt
- docs/norate_screen/policies/old-thrust-seed3.pt
- docs/norate_screen/policies/old-thrust-seed4.pt
- docs/norate_screen/policies/rescale-seed0.pt
- docs/norate_screen/policies/rescale-seed1.pt
- docs/norate_screen/policies/baseline-seed0.pt
- docs/norate_screen/policies/baseline-seed1.pt
- docs/norate_screen/policies/cog-walk-seed0.pt
- docs/norate_screen/policies/cog-walk-seed1.pt
- docs/norate_screen/policies/heading-seed0.pt
- docs/norate_screen/policies/heading-seed1.pt
- docs/norate_screen/policies/speed-min-0-seed0.pt
- docs/norate_screen/policies/speed-min-0-seed1.pt
- docs/norate_screen/policies/200-its-seed0.pt
- docs/norate_screen/policies/200-its-seed1.pt
wall_s: 11342.9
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
note: 'ran on the working tree that 3ef8b66 committed (200-its: at c7f3cbf+, the same
  recipe and library code), two trainings side by side on the 2 cores (wall_s is the
  sum over rows); runs/norate_screen/{a,b,c,d} merged into docs/norate_screen'
