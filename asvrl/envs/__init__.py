"""Simulation stages: ``ASVEnv`` (stage 1, batched torch), ``KingfisherTwin`` (stage 2, NumPy), and
the parameter dataclasses of :mod:`asvrl.spec` they read (re-exported here).

The env classes load on first use (PEP 562): a process that needs only the twin (the HIL twin
side, a scenario script) does not pay for torch and torchrl, and one that needs only stage 1
does not load the twin.
"""

from __future__ import annotations

import importlib

from asvrl.spec import (
    BOLLARD_PULL_TABLE,
    PARAM_KEYS,
    HydrostaticParams,
    RewardWeights,
    TaskParams,
    ThrusterParams,
    VesselParams,
    WindageParams,
)

_LAZY = {
    "ASVEnv": "asvrl.envs.asv_env",
    "KingfisherTwin": "asvrl.envs.twin",
    "KingfisherTwinEnv": "asvrl.envs.twin",
    "TwinConfig": "asvrl.envs.twin",
}

__all__ = [
    "ASVEnv",
    "KingfisherTwin",
    "KingfisherTwinEnv",
    "TwinConfig",
    "PARAM_KEYS",
    "BOLLARD_PULL_TABLE",
    "HydrostaticParams",
    "RewardWeights",
    "TaskParams",
    "ThrusterParams",
    "WindageParams",
    "VesselParams",
]


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'asvrl.envs' has no attribute {name!r}")


from asvrl import _register_gym_envs  # noqa: E402,F401 - registered on `import asvrl` (kept for `import asvrl.envs`)
