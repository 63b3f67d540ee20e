commit: 897461a
clean: true
date: '2026-12-21'
command: python -m asvrl train --preset fast --seeds 0 1 2 3 4 --threads 1 --no-progress
  --out runs/fast_rl (stopped after seed 2); python recipes/twin_study.py --group
  rate_limited_fast runs/fast_rl/seed0/policy.pt runs/fast_rl/seed1/policy.pt runs/fast_rl/seed2/policy.pt
  --conditions 01-Ideal 02-LocDelay 05-ThrLoE10 06-ThrLoE30 07-ThrLoE50 08-DynPert
  09-DynPertStr 10-PNoise05px 11-PNoise25px 12-PNoise50px 13-CombPert 14-CombPertStr
  --variants 'stage 1' 'stage 2 (default twin)' 'stage 2, calm water (no weather)'
  'stage 2, MCU ticking at 10 Hz with the commands (stage 1'"'"'s limiter)' 'stage
  2, calm water, MCU at 10 Hz' 'stage 2, calm water, MCU at 10 Hz, no sensor errors'
  --workers 1 --out runs/gap_direction/rl; python recipes/twin_study.py --group no_rate_limit
  runs/norate_screen/b/policies/baseline-seed0.pt runs/norate_screen/b/policies/baseline-seed1.pt
  --conditions 03-NoRateLim 04-LDandNRL --variants 'stage 1' 'stage 2 (default twin)'
  'stage 2, calm water (no weather)' 'stage 2, MCU ticking at 10 Hz with the commands
  (stage 1'"'"'s limiter)' 'stage 2, calm water, MCU at 10 Hz' 'stage 2, calm water,
  MCU at 10 Hz, no sensor errors' --workers 1 --out runs/gap_direction/nrl
seeds:
- 0
- 1
- 2
config:
  rate_limited: asvrl train --preset fast (train-authors), seeds 0-2
  no_rate_limit: the norate screen's baseline policies (train-authors-norate, paper
    PPO, 120 iterations), seeds 0-1
  evaluation_seed: 0
  goals: the 15 paper goals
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
- recipes/twin_study.py
files:
- docs/gap_direction/rate_limited/rows.csv
- docs/gap_direction/rate_limited/table.md
- docs/gap_direction/no_rate_limit/rows.csv
- docs/gap_direction/no_rate_limit/table.md
- docs/gap_direction/policies/rate_limited_fast-seed0.pt
- docs/gap_direction/policies/rate_limited_fast-seed1.pt
- docs/gap_direction/policies/rate_limited_fast-seed2.pt
wall_s: 2415.0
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
note: ran on the working tree that 3ef8b66 committed (beside two screen trainings
  on the same 2 cores); runs/gap_direction/{rl,nrl} copied to docs/gap_direction/{rate_limited,no_rate_limit},
  the three rate-limited policies to docs/gap_direction/policies; the no-rate-limit
  policies are docs/norate_screen/policies/baseline-seed{0,1}.pt
