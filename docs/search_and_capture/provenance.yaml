commit: ddae3b7
clean: true
date: '2026-12-22'
command: python recipes/sweep.py --config docs/sac_policies.yaml --out runs/reproduce/sweep_results;
  python recipes/search_and_capture.py --policy runs/reproduce/sweep_results/trials/rate_limited-seed*/policy.pt
  --experiment E1 cluster drift --arbiter paper tracking tour --seeds 0 1 2 3 4 --out
  docs/search_and_capture/main --no-progress; python recipes/search_and_capture.py
  --policy runs/reproduce/sweep_results/trials/rate_limited-seed*/policy.pt --experiment
  E2 --arbiter paper tracking tour --seeds 0 --out docs/search_and_capture/e2 --no-progress;
  python recipes/search_and_capture.py --policy runs/reproduce/sweep_results/trials/rate_limited-seed*/policy.pt
  --experiment E3 --arbiter paper tracking tour --seeds 0 --out docs/search_and_capture/e3
  --no-progress; python recipes/search_and_capture.py --render docs/search_and_capture/main/runs.csv
  docs/search_and_capture/e2/runs.csv docs/search_and_capture/e3/runs.csv --out docs/search_and_capture
seeds:
- 0
- 1
- 2
- 3
- 4
config: {}
depends_on:
- asvrl/integration
- asvrl/perception
- asvrl/evaluation
- asvrl/envs
- asvrl/transforms
- asvrl/spec
- asvrl/perception
- asvrl/deploy
files:
- docs/search_and_capture/main/runs.csv
- docs/search_and_capture/e2/runs.csv
- docs/search_and_capture/e3/runs.csv
- docs/search_and_capture/e3/perception.csv
- docs/search_and_capture/summary.csv
- docs/search_and_capture/table.md
wall_s: 4950.7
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
