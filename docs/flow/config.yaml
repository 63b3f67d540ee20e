groups:
  paper:
  - runs/reproduce/sweep_results/trials/rate_limited-seed0/policy.pt
  - runs/reproduce/sweep_results/trials/rate_limited-seed1/policy.pt
  - runs/reproduce/sweep_results/trials/rate_limited-seed2/policy.pt
  - runs/reproduce/sweep_results/trials/rate_limited-seed3/policy.pt
  - runs/reproduce/sweep_results/trials/rate_limited-seed4/policy.pt
  robust:
  - docs/flow/training/seed0/policy.pt
  - docs/flow/training/seed1/policy.pt
  - docs/flow/training/seed2/policy.pt
  - docs/flow/training/seed3/policy.pt
  - docs/flow/training/seed4/policy.pt
speeds:
- 0.1
- 0.2
- 0.3
directions:
- 0
- 45
- 90
- 135
- 180
- 225
- 270
- 315
stages:
- 1
- 2
twins:
- full
conditions:
- 01-Ideal
- 15-Cur20Cross
- 16-Cur30Cross
- 17-Cur30Head
- 18-Cur30Follow
- 19-Wind5Cross
- 20-CurWind
- cur0.10@000
- cur0.10@045
- cur0.10@090
- cur0.10@135
- cur0.10@180
- cur0.10@225
- cur0.10@270
- cur0.10@315
- cur0.20@000
- cur0.20@045
- cur0.20@090
- cur0.20@135
- cur0.20@180
- cur0.20@225
- cur0.20@270
- cur0.20@315
- cur0.30@000
- cur0.30@045
- cur0.30@090
- cur0.30@135
- cur0.30@180
- cur0.30@225
- cur0.30@270
- cur0.30@315
