"""How much the issue-11 metric corrections move the numbers: the same trials scored by this
version's ``episode_metrics`` and by an earlier version's (a copy of its ``metrics.py``).

    git show c50e485:asvrl/evaluation/metrics.py > /tmp/old_metrics.py
    python recipes/compare_metric_versions.py --old /tmp/old_metrics.py --policy P.pt [--conditions 01-Ideal ...]

Per stage and condition (the paper's 15 goals): NE with both (and the old one's bias), the mean
and largest change of FD, NT, and how many successes change.
"""

from __future__ import annotations

import argparse
import importlib.util

import numpy as np
import torch

from asvrl.evaluation import run_stage1, run_stage2


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--old", required=True, help="path of the earlier metrics.py")
    ap.add_argument("--policy", required=True)
    ap.add_argument("--conditions", nargs="+", default=["01-Ideal", "12-PNoise50px"])
    args = ap.parse_args(argv)
    spec = importlib.util.spec_from_file_location("old_metrics", args.old)
    old_metrics = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(old_metrics)
    torch.set_num_threads(1)
    pol = torch.jit.load(args.policy)
    print("| stage | condition | NE old / new (old bias) | FD old / new, largest change [m] | NT old / new | SR changed |")
    print("|---|---|---|---|---|---|")
    for st, run in ((1, run_stage1), (2, run_stage2)):
        for cond in args.conditions:
            pairs = {k: [] for k in ("NE", "FD", "NT", "SR")}
            for tr in run(pol, cond).trials:
                old = old_metrics.episode_metrics(tr)
                for k in pairs:
                    pairs[k].append((float(old[k][0]), float(tr["metrics"][k][0])))
            a = {k: np.array(v) for k, v in pairs.items()}
            bias = 100 * (a["NE"][:, 0].mean() / a["NE"][:, 1].mean() - 1)
            print(f"| {st} | {cond} | {a['NE'][:, 0].mean():.2f} / {a['NE'][:, 1].mean():.2f} ({bias:+.1f} %) | "
                  f"{a['FD'][:, 0].mean():.4f} / {a['FD'][:, 1].mean():.4f}, {np.abs(a['FD'][:, 0] - a['FD'][:, 1]).max():.4f} | "
                  f"{a['NT'][:, 0].mean():.3f} / {a['NT'][:, 1].mean():.3f} | {int((a['SR'][:, 0] != a['SR'][:, 1]).sum())} of {len(a['SR'])} |")  # fmt: skip


if __name__ == "__main__":
    main()
