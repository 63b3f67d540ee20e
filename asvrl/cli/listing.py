"""What the other commands take by name: conditions, training presets, HIL scenarios, missions.

    asvrl list conditions      # the 14 paper conditions, current and wind, the training stacks
    asvrl list presets         # the training presets (asvrl train --preset NAME) and what each sets
    asvrl list scenarios       # the HIL scenarios (asvrl hil --scenarios NAME ...)
    asvrl list experiments     # the search-and-capture missions (asvrl mission --experiment NAME)
    asvrl list layouts         # the named obstacle layouts (run_stage1(..., layout=NAME))
"""

from __future__ import annotations

import argparse

KINDS = ("conditions", "presets", "scenarios", "experiments", "layouts")


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("kind", choices=KINDS, help="what to list")


def rows(kind: str) -> list[tuple[str, str]]:
    """(name, one line) of every ``kind``."""
    if kind == "conditions":
        from asvrl.spec.conditions import CONDITIONS

        return [(n, c.description) for n, c in CONDITIONS.items()]
    if kind == "presets":
        from asvrl.training.config import PRESETS

        return [(n, ", ".join(f"{k}={v}" for k, v in p.items()) or "the paper's configuration (PPOConfig's defaults)")
                for n, p in PRESETS.items()]  # fmt: skip
    if kind == "scenarios":
        from asvrl.cli.hil import SCENARIO_NAMES

        return [(k, f"{name}: {expect}") for k, (name, expect) in SCENARIO_NAMES.items()] + [("goals", "both goal scenarios")]
    if kind == "layouts":
        from asvrl.spec.obstacles import LAYOUTS

        return [(n, f"{len(lay.discs)} discs ({', '.join(sorted({d.kind for d in lay.discs}))}), "
                    f"{len(lay.walls)} walls ({', '.join(sorted({w.kind for w in lay.walls})) or 'none'})")
                for n, lay in LAYOUTS.items()]  # fmt: skip
    from asvrl.cli.mission import EXPERIMENT_NAMES

    return [(n, "") for n in EXPERIMENT_NAMES]


def run(args: argparse.Namespace, ap: argparse.ArgumentParser) -> None:
    items = rows(args.kind)
    width = max(len(n) for n, _ in items)
    for name, text in items:
        print(f"{name:{width}s}  {text}".rstrip())
