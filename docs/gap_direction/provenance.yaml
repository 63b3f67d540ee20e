commit: d962b1a
clean: true
date: '2026-12-23'
command: python -m asvrl train --preset fast --seeds 0 1 2 --threads 1 --no-progress
  --out runs/reproduce/fast_rl; python recipes/twin_study.py --group rate_limited_fast
  runs/reproduce/fast_rl/seed0/policy.pt runs/reproduce/fast_rl/seed1/policy.pt runs/reproduce/fast_rl/seed2/policy.pt
  --conditions 01-Ideal 02-LocDelay 05-ThrLoE10 06-ThrLoE30 07-ThrLoE50 08-DynPert
  09-DynPertStr 10-PNoise05px 11-PNoise25px 12-PNoise50px 13-CombPert 14-CombPertStr
  --variants 'stage 1' 'stage 2 (default twin)' 'stage 2, calm water (no weather)'
  'stage 2, MCU ticking at 10 Hz with the commands (stage 1'"'"'s limiter)' 'stage
  2, calm water, MCU at 10 Hz' 'stage 2, calm water, MCU at 10 Hz, no sensor errors'
  --workers 1 --out docs/gap_direction/rate_limited; python recipes/twin_study.py
  --group no_rate_limit docs/norate_screen/policies/baseline-seed0.pt docs/norate_screen/policies/baseline-seed1.pt
  --conditions 03-NoRateLim 04-LDandNRL --variants 'stage 1' 'stage 2 (default twin)'
  'stage 2, calm water (no weather)' 'stage 2, MCU ticking at 10 Hz with the commands
  (stage 1'"'"'s limiter)' 'stage 2, calm water, MCU at 10 Hz' 'stage 2, calm water,
  MCU at 10 Hz, no sensor errors' --workers 1 --out docs/gap_direction/no_rate_limit
seeds:
- 0
- 1
- 2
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
- recipes/twin_study.py
files:
- docs/gap_direction/rate_limited/rows.csv
- docs/gap_direction/no_rate_limit/rows.csv
wall_s: 1551.4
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
