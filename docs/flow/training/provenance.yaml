commit: de283a4
clean: true
date: '2026-12-22'
command: python recipes/train_ppo.py --current --iterations 120 --seeds 0 1 2 3 4
  --threads 1 --no-progress --out docs/flow/training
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
files:
- docs/flow/training/summary.csv
wall_s: 2369.9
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
note: 'recorded after the run: this command ran under `recipes/reproduce.py --only
  flow` on 2026-12-22, started at commit a1b7f71 (one thread, beside the search-and-capture
  section), and that section failed in its next command (the flow study, fixed since);
  the section was then split in two. Nothing under this section''s depends_on changed
  between that run and this commit. wall_s: the five trainings'' sum (runs/reproduce/logs/flow.log).'
