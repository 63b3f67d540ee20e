"""How much the issue-11 metric corrections move the numbers: the same trials scored by this
version's ``episode_metrics`` and by an earlier version's (a copy of its ``metrics.py``).

    python recipes/compare_metric_versions.py --old-commit c50e485 --policy P.pt [--conditions 01-Ideal ...] [--out T.md]

(``--old PATH`` takes a copy of the earlier ``metrics.py`` instead of a commit of this repository.)

Per stage and condition (the paper's 15 goals): NE with both (and the old one's bias), the mean
and largest change of FD, NT, and how many successes change.
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import torch

from asvrl.evaluation import run_stage1, run_stage2


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    old = ap.add_mutually_exclusive_group(required=True)
    old.add_argument("--old", help="path of the earlier metrics.py")
    old.add_argument("--old-commit", help="a commit of this repository: its asvrl/evaluation/metrics.py")
    ap.add_argument("--policy", required=True)
    ap.add_argument("--conditions", nargs="+", default=["01-Ideal", "12-PNoise50px"])
    ap.add_argument("--out", default=None, help="also write the table here (Markdown)")
    args = ap.parse_args(argv)
    path = args.old
    if args.old_commit:
        src = subprocess.run(["git", "show", f"{args.old_commit}:asvrl/evaluation/metrics.py"], capture_output=True,
                             text=True, check=True, cwd=Path(__file__).resolve().parents[1]).stdout  # fmt: skip
        path = str(Path(tempfile.mkdtemp()) / "old_metrics.py")
        Path(path).write_text(src)
    spec = importlib.util.spec_from_file_location("old_metrics", path)
    old_metrics = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(old_metrics)
    torch.set_num_threads(1)
    pol = torch.jit.load(args.policy)
    lines = ["| stage | condition | NE old / new (old bias) | FD old / new, largest change [m] | NT old / new | SR changed |",
             "|---|---|---|---|---|---|"]  # fmt: skip
    for st, run in ((1, run_stage1), (2, run_stage2)):
        for cond in args.conditions:
            pairs = {k: [] for k in ("NE", "FD", "NT", "SR")}
            for tr in run(pol, cond).trials:
                old = old_metrics.episode_metrics(tr)
                for k in pairs:
                    pairs[k].append((float(old[k][0]), float(tr["metrics"][k][0])))
            a = {k: np.array(v) for k, v in pairs.items()}
            bias = 100 * (a["NE"][:, 0].mean() / a["NE"][:, 1].mean() - 1)
            lines.append(f"| {st} | {cond} | {a['NE'][:, 0].mean():.2f} / {a['NE'][:, 1].mean():.2f} ({bias:+.1f} %) | "
                  f"{a['FD'][:, 0].mean():.4f} / {a['FD'][:, 1].mean():.4f}, {np.abs(a['FD'][:, 0] - a['FD'][:, 1]).max():.4f} | "
                  f"{a['NT'][:, 0].mean():.3f} / {a['NT'][:, 1].mean():.3f} | {int((a['SR'][:, 0] != a['SR'][:, 1]).sum())} of {len(a['SR'])} |")  # fmt: skip
    print("\n".join(lines))
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
