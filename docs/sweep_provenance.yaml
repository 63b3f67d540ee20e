commit: 214fdd9
clean: true
date: '2026-12-22'
command: python recipes/sweep.py --config docs/sweep_results.yaml --out runs/reproduce/sweep_results;
  python recipes/baseline_ablation.py --out runs/reproduce/baseline --sweep runs/reproduce/sweep_results
  --report docs/sweep_report.md --summary docs/sweep_summary.csv; python recipes/sweep_figures.py
  runs/reproduce/sweep_results --out docs/figures --summary docs/sweep_summary.csv
  --gap-table docs/gap_table.md --trials docs/sweep_trials.csv --rows docs/sweep_rows.csv.gz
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
- asvrl/sweep
- asvrl/baselines.py
- docs/sweep_results.yaml
files:
- docs/sweep_summary.csv
- docs/sweep_report.md
- docs/gap_table.md
- docs/sweep_trials.csv
- docs/sweep_rows.csv.gz
- docs/figures/sweep_metrics.png
- docs/figures/sweep_learning_curves.png
wall_s: 4513.8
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
