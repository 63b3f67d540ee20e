# The five rate-limited policies behind the search-and-capture section of RESULTS.md (issue 28):
#   python recipes/sweep.py --config docs/sac_policies.yaml --out runs/sweep_results
# (the rate_limited variant of docs/sweep_results.yaml; evaluated on 01-Ideal in stage 1 only)
seeds: [0, 1, 2, 3, 4]
variants:
  - {name: rate_limited, condition: train-authors}
ppo: {iterations: 120}
stages: [1]
conditions: [01-Ideal]
eval_seed: 0
threads: 1
max_retries: 2
