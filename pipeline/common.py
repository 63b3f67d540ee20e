"""Helpers shared by the renderers (``results_tables``, ``results_sweep``, ``results_readme``)."""

from __future__ import annotations

import csv
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAPER_TABLE = ROOT / "asvrl" / "evaluation" / "data" / "paper_table_metrics.csv"


def _rows(path: Path) -> list[dict]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _load(path: Path) -> dict:
    import yaml

    return yaml.safe_load(path.read_text())


def _paper() -> dict[str, dict[str, float]]:
    """The paper's results table by experiment (``sim_*``, ``field_*``, ``gap_*`` columns)."""
    return {r["experiment"]: {k: float(v) for k, v in r.items() if k != "experiment"} for r in _rows(PAPER_TABLE)}
