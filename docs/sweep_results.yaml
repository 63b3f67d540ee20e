# The sweep behind the ablation table of RESULTS.md:
#   python recipes/sweep.py --config docs/sweep_results.yaml --out runs/sweep_results
seeds: [0, 1, 2, 3, 4]
variants:
  - {name: rate_limited, condition: train-authors}
  - {name: no_rate_limit, condition: train-authors-norate}
  - {name: no_rate_limit_paperdr, condition: train-norate}
ppo: {iterations: 120}
stages: [1, 2]
eval_seed: 0
threads: 1
max_retries: 2
