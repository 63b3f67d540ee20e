"""Validation while training: a suite of stage-1 cells, as data, and the score that picks a checkpoint.

A :class:`ValidationSuite` is a list of :class:`ValidationCell` (a condition, by name or as data,
and a goal set: the paper's 15 by default, or ranges x bearings), YAML round trip included.
:func:`flow_cells` generates the disturbance cells the paper's 14 never test: steady currents
over speeds and directions *relative to the start heading* (every trial starts at heading 0, so
a direction is relative), with and without wind, loss of effectiveness, localization delay.
:func:`validate` runs every cell in stage 1 (one batched env per cell) and returns a row per cell
(goals reached, SR, mean NT, the worst final distance, and collisions where there are obstacles);
:func:`suite_score` orders checks: the worst cell's SR first, then the mean SR, then the lowest
mean NT. A cell is a held-out test only if the training never saw it: the suites here are
disturbances at fixed values the training draws at random, so they test generalisation inside
the training distribution, stated as such.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from asvrl.spec.conditions import Condition, get_condition
from asvrl.spec.disturbances import FlowSpec, LossOfEffectiveness

__all__ = ["ValidationCell", "ValidationSuite", "flow_cells", "default_suite", "validate", "suite_score", "SCORE_RULE"]

#: how a validation check is scored (higher is better)
SCORE_RULE = "the worst cell's SR, then the mean SR over the cells, then the lowest mean NT (s/m) over the cells"


@dataclass
class ValidationCell:
    """One cell: ``condition`` (a registered name or a :class:`Condition`) on ``ranges`` x
    ``bearings_deg`` goals (empty: the paper's 15); ``layout`` for a policy with range beams (a
    name of :data:`~asvrl.spec.obstacles.LAYOUTS`, or ``"open water"``)."""

    name: str
    condition: str | Condition = "01-Ideal"
    ranges: tuple[float, ...] = ()
    bearings_deg: tuple[float, ...] = ()
    layout: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"ValidationCell: a cell needs a name, got {self.name!r}")
        if bool(self.ranges) != bool(self.bearings_deg):
            raise ValueError(f"ValidationCell {self.name}: give both ranges and bearings_deg, or neither")
        if any(not (isinstance(r, (int, float)) and math.isfinite(r) and r > 0) for r in self.ranges):
            raise ValueError(f"ValidationCell {self.name}: ranges must be finite and > 0, got {self.ranges}")
        get_condition(self.condition)  # an unknown name fails here, not mid-training


@dataclass
class ValidationSuite:
    """The cells of a check, evaluated every ``every`` training iterations."""

    cells: list[ValidationCell] = field(default_factory=list)
    every: int = 50

    def __post_init__(self) -> None:
        if not self.cells:
            raise ValueError("ValidationSuite: at least one cell")
        if isinstance(self.every, bool) or not isinstance(self.every, int) or self.every < 1:
            raise ValueError(f"ValidationSuite.every must be an integer >= 1, got {self.every!r}")
        names = [c.name for c in self.cells]
        if len(set(names)) != len(names):
            raise ValueError(f"ValidationSuite: cell names repeat: {names}")


def flow_cells(speeds=(0.1, 0.3), directions_deg=(0, 45, 90, 135, 180, 225, 270, 315), wind: float = 0.0,
               base: str = "01-Ideal") -> list[ValidationCell]:  # fmt: skip
    """Steady currents at ``speeds`` [m/s] toward each of ``directions_deg`` relative to the start
    heading (0: pushing the boat on, 180: against it), with a ``wind`` [m/s] toward the same
    direction when > 0, on ``base``'s stack."""
    b = get_condition(base)
    cells = []
    for s in speeds:
        for d in directions_deg:
            flow = FlowSpec(current_speed=(s, s), current_direction_deg=(d, d), wind_speed=(wind, wind),
                            wind_direction_deg=(d, d))  # fmt: skip
            name = f"current {s:g} m/s @ {d:g} deg" + (f", wind {wind:g} m/s" if wind > 0 else "")
            cells.append(ValidationCell(name, Condition(name, "validation", name, b.policy, rate_limit=b.rate_limit,
                                                        flow=flow, task=b.task, ranges=b.ranges)))  # fmt: skip
    return cells


def default_suite(condition: str | Condition = "train", every: int = 100) -> ValidationSuite:
    """The suite a training on ``condition`` is checked on: 01-Ideal on the paper's 15 goals (with
    the condition's beams, in open water, when it has a range sensor), and on the 5 goals at 6 m
    (-30 .. 30 deg) loss of effectiveness 30 %, a 0.1 s localization delay and steady currents of
    0.2 m/s in 8 directions relative to the start heading (65 trials; ~3 s on this 2-core CPU,
    every 100 iterations of ``--preset fast``: about 5 % of its training time)."""
    c = get_condition(condition)
    rate = c.rate_limit if c.rate_limit is not None else None
    task = None
    if c.ranges is not None and c.task is not None:
        from dataclasses import replace

        task = replace(c.task, obstacles=None)
    mk = lambda name, **kw: Condition(name, "validation", name, c.policy, rate_limit=rate, task=task, ranges=c.ranges, **kw)  # noqa: E731
    layout = "open water" if c.ranges is not None else None
    g = {"ranges": (6.0,) * 5, "bearings_deg": (-30.0, -15.0, 0.0, 15.0, 30.0), "layout": layout}
    cells = [ValidationCell("ideal", mk("ideal"), layout=layout),
             ValidationCell("loss of effectiveness 30 %", mk("LoE 30 %", loe=LossOfEffectiveness(0.3)), **g),
             ValidationCell("localization delay 0.1 s", mk("delay 0.1 s", delay_s=0.1), **g)]  # fmt: skip
    for d in range(0, 360, 45):
        flow = FlowSpec(current_speed=(0.2, 0.2), current_direction_deg=(d, d))
        cells.append(ValidationCell(f"current 0.2 m/s @ {d} deg", mk(f"current 0.2 @ {d}", flow=flow), **g))
    return ValidationSuite(cells, every=every)


def validate(policy, suite: ValidationSuite, seed: int = 0) -> tuple[list[dict], float]:
    """Every cell of ``suite`` in stage 1: ``(rows, wall seconds)``, a row per cell (``cell``,
    ``goals_reached``, ``SR``, ``mean_NT``, ``max_FD``, and ``collision`` with obstacles)."""
    from asvrl.evaluation import run_stage1
    from asvrl.evaluation.goals import GoalSet, paper_goals
    from asvrl.spec.obstacles import ObstacleLayout

    t0 = time.perf_counter()
    rows = []
    for cell in suite.cells:
        goals = GoalSet(tuple(cell.ranges), tuple(cell.bearings_deg)) if cell.ranges else paper_goals()
        layout = ObstacleLayout(name="open water") if cell.layout == "open water" else cell.layout
        m = run_stage1(policy, cell.condition, goals, seed=seed, layout=layout).numpy()
        nt = m["NT"][m["crossed"]]
        row = {"cell": cell.name, "goals_reached": int((m["SR"] > 0).sum()), "SR": float(m["SR"].mean()),
               "mean_NT": float(nt.mean()) if len(nt) else math.nan, "max_FD": float(m["FD"].max())}  # fmt: skip
        if "collision" in m:
            row["collision"] = float(m["collision"].mean())
        rows.append(row)
    return rows, time.perf_counter() - t0


def suite_score(rows: list[dict]) -> tuple[float, float, float]:
    """:data:`SCORE_RULE` as a tuple (higher is better)."""
    srs = [r["SR"] for r in rows]
    nts = [r["mean_NT"] for r in rows if math.isfinite(r["mean_NT"])]
    return min(srs), sum(srs) / len(srs), -(sum(nts) / len(nts) if nts else math.inf)
