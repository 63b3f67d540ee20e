section: Search and capture (RESULTS.md)
code_commit: 'a71f468 (missions: tracker, tour arbiter, evaluator); runs.csv files copied at b444d7b'
policies:
  command: python recipes/sweep.py --config docs/sac_policies.yaml --out runs/sweep_results
  trials: docs/sac_policies_trials.csv
  seeds:
  - 0
  - 1
  - 2
  - 3
  - 4
# the commands in today's flag vocabulary (as run, --seeds N meant the seeds 0 .. N-1; the same runs)
commands:
- python recipes/search_and_capture.py --policy runs/sweep_results/trials/rate_limited-seed*/policy.pt --experiment E1 cluster drift --arbiter paper tracking tour --seeds 0 1 2 3 4 --out runs/sac/main --no-progress
- python recipes/search_and_capture.py --policy runs/sweep_results/trials/rate_limited-seed*/policy.pt --experiment E2 --arbiter paper tracking tour --seeds 0 --out runs/sac/e2 --no-progress
- python recipes/search_and_capture.py --policy runs/sweep_results/trials/rate_limited-seed*/policy.pt --experiment E3 --arbiter paper tracking tour --seeds 0 --out runs/sac/e3 --no-progress
- python recipes/search_and_capture.py --render docs/search_and_capture_runs.csv docs/search_and_capture_runs_E3.csv --out runs/sac/all
- python recipes/tour_bound.py --policy runs/sweep_results/trials/rate_limited-seed*/policy.pt --seeds 0 1 2 3 4 --out runs/tour_bound
- python benchmarks/mission_speed.py --policy runs/sweep_results/trials/rate_limited-seed0/policy.pt --skip-e3 --repeat 2
data:
- docs/search_and_capture_runs.csv
- docs/search_and_capture_runs_E3.csv
- docs/search_and_capture_perception.csv
- docs/tour_bound/fit.csv
- docs/tour_bound/bound.csv
- docs/mission_speed.md
mission_seeds:
  E1:
  - 0
  - 1
  - 2
  - 3
  - 4
  cluster:
  - 0
  - 1
  - 2
  - 3
  - 4
  drift:
  - 0
  - 1
  - 2
  - 3
  - 4
  E2:
  - 0
  E3:
  - 0
wall_time_s:
  E1+cluster+drift: 2199
  E2: 137
  E3: 1749
note: the E1/cluster/drift and E3 runs ran side by side (one per core), so their wall times are inflated; docs/mission_speed.md has the wall times of E1 alone
versions:
  torch: 2.13.0+cpu
  numpy: 2.4.6
  scipy: 1.17.1
  filterpy: 2.0.0
  opencv-python-headless: 5.1.0.95
  torchrl: 0.14.1
  tensordict: 0.14.3
python: 3.11.7
machine:
  cores: 2
  cpu: Intel(R) Xeon(R) Processor
