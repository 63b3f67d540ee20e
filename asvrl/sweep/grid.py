"""A sweep as data: seeds x training variants x evaluation conditions x stages (YAML round trip)."""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from asvrl.spec.conditions import NO_RATE_LIMIT, PAPER_CONDITIONS, RATE_LIMITED, get_condition
from asvrl.spec.io import from_dict, to_dict

__all__ = ["TrainVariant", "Trial", "SweepConfig"]


#: what a variant name may be (it becomes a folder name)
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,99}")


@dataclass
class TrainVariant:
    """One way of training a policy.

    Attributes:
        name: short id used in trial names (``"rate_limited"``).
        condition: the training condition of :mod:`asvrl.spec.conditions` (``"train-authors"``, ...).
        ppo: :class:`~asvrl.training.PPOConfig` overrides for this variant (on top of the sweep's).
    """

    name: str
    condition: str
    ppo: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # the name becomes a folder under OUT/trials: letters, digits, "_", "-", "." only, no ".."
        if not isinstance(self.name, str) or not _NAME.fullmatch(self.name) or ".." in self.name:
            raise ValueError(f"TrainVariant name {self.name!r} must be letters, digits, '_', '-' or '.' "
                             "(no path separators, no '..', not starting with '.')")  # fmt: skip

    @property
    def policy(self) -> str:
        """Which evaluation conditions this policy serves (their ``policy`` field)."""
        return get_condition(self.condition).policy


@dataclass(frozen=True)
class Trial:
    """One unit of work: train one variant with one seed, export it, evaluate it.

    ``conditions`` are the sweep's evaluation conditions whose ``policy`` is this variant's.
    """

    variant: str
    seed: int
    train_condition: str
    ppo: tuple[tuple[str, Any], ...]
    conditions: tuple[str, ...]
    stages: tuple[int, ...]
    goals: tuple[tuple[float, float], ...] | None
    eval_seed: int

    @property
    def id(self) -> str:
        return f"{self.variant}-seed{self.seed}"

    def to_dict(self) -> dict[str, Any]:
        return {**dataclasses.asdict(self), "ppo": dict(self.ppo), "id": self.id}


@dataclass
class SweepConfig:
    """The grid and how to run it.

    Attributes:
        seeds: training seeds (>= 5 for results that show a spread).
        variants: the training variants (default: the two policies of the paper's ablation, with
            the authors'-code domain randomization as in ``make demo``).
        ppo: PPOConfig overrides shared by every trial (default: 120 iterations).
        conditions: evaluation conditions (default: the paper's 14).
        stages: 1 (``ASVEnv``), 2 (the twin) or both.
        goals: ``None`` for the paper's 15, else (range [m], bearing [deg]) pairs.
        eval_seed: seed of the evaluation runs (the same for every trial: matched trials).
        threads: CPU threads per trial (its Ray resource request).
        gpu_fraction: GPU share per trial on a cluster with GPUs (0: CPU only; trials then train
            on ``cuda`` when > 0).
        max_retries: retries of a failed or killed trial before it is reported as failed.
    """

    seeds: list[int] = field(default_factory=lambda: [0, 1, 2, 3, 4])
    variants: list[TrainVariant] = field(default_factory=lambda: [
        TrainVariant("rate_limited", "train-authors"), TrainVariant("no_rate_limit", "train-authors-norate")])  # fmt: skip
    ppo: dict[str, Any] = field(default_factory=lambda: {"iterations": 120})
    conditions: list[str] = field(default_factory=lambda: list(PAPER_CONDITIONS))
    stages: list[int] = field(default_factory=lambda: [1, 2])
    goals: list[list[float]] | None = None
    eval_seed: int = 0
    threads: int = 2
    gpu_fraction: float = 0.0
    max_retries: int = 2

    def __post_init__(self) -> None:
        if not self.seeds or len(set(self.seeds)) != len(self.seeds) or any(s < 0 for s in self.seeds):
            raise ValueError(f"seeds must be distinct integers >= 0, got {self.seeds}")
        if not self.variants or len({v.name for v in self.variants}) != len(self.variants):
            raise ValueError("variants need distinct names")
        for c in [*self.conditions, *(v.condition for v in self.variants)]:
            get_condition(c)  # KeyError naming an unknown condition
        if not self.stages or any(s not in (1, 2) for s in self.stages):
            raise ValueError(f"stages must be 1 and/or 2, got {self.stages}")
        for i, g in enumerate(self.goals or []):  # checked here, not after the training
            ok = isinstance(g, (list, tuple)) and len(g) == 2 and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in g)
            if not ok or g[0] <= 0:
                raise ValueError(f"goals[{i}] must be (range > 0 [m], bearing [deg]), got {g!r}")
        if self.threads < 1 or self.max_retries < 0 or not 0.0 <= self.gpu_fraction <= 1.0:
            raise ValueError("threads >= 1, max_retries >= 0 and gpu_fraction in [0, 1] are required")
        served = {v.policy for v in self.variants}
        orphans = [c for c in self.conditions if get_condition(c).policy not in served]
        if orphans:
            raise ValueError(f"conditions {orphans} need a {NO_RATE_LIMIT!r} or {RATE_LIMITED!r} policy no variant trains")

    def trials(self) -> list[Trial]:
        """Every (variant, seed) trial with the conditions its policy serves."""
        out = []
        for v in self.variants:
            conds = tuple(c for c in self.conditions if get_condition(c).policy == v.policy)
            if not conds:  # this policy serves none of the conditions asked for
                continue
            ppo = {**self.ppo, **v.ppo, "threads": self.threads}
            if self.gpu_fraction > 0:
                ppo.setdefault("device", "cuda")
            goals = tuple(tuple(float(x) for x in g) for g in self.goals) if self.goals is not None else None
            for s in self.seeds:
                out.append(Trial(v.name, s, v.condition, tuple(sorted(ppo.items())), conds, tuple(self.stages), goals,
                                 self.eval_seed))  # fmt: skip
        return out

    def to_yaml(self, path: str | Path) -> None:
        Path(path).write_text(yaml.safe_dump(to_dict(self), sort_keys=False))

    @classmethod
    def from_yaml(cls, path: str | Path) -> SweepConfig:
        return from_dict(cls, yaml.safe_load(Path(path).read_text()), f"{Path(path).name}: SweepConfig")
