"""Simulation stages: ``ASVEnv`` (stage 1, batched torch) and their parameter dataclasses."""

from asvrl.envs.asv_env import PARAM_KEYS, ASVEnv
from asvrl.envs.params import (
    BOLLARD_PULL_TABLE,
    HydrostaticParams,
    RewardWeights,
    TaskParams,
    ThrusterParams,
    VesselParams,
)
from asvrl.envs.twin import KingfisherTwin, KingfisherTwinEnv, TwinConfig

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
    "VesselParams",
]


def _register() -> None:
    import gymnasium as gym

    if "asvrl/KingfisherCapture-v0" not in gym.registry:
        gym.register(
            id="asvrl/KingfisherCapture-v0",
            entry_point="asvrl.envs.gym_adapter:KingfisherCaptureGym",
        )
    if "asvrl/KingfisherTwin-v0" not in gym.registry:
        gym.register(id="asvrl/KingfisherTwin-v0", entry_point="asvrl.envs.twin.gym_env:KingfisherTwinEnv")


_register()
