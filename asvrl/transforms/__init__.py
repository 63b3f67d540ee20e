"""Composable TorchRL transforms for the realism effects of the paper, and the 14 conditions.

Stack them nearest-the-env first, :class:`CaptureObservation` last::

    env = TransformedEnv(ASVEnv(num_envs=64), Compose(
        PerceptionNoise(radius_px=25), LocalizationDelay(0.1), ActuatorRateLimit(),
        ThrusterLoE(0.3), CaptureObservation()))

:class:`WaterCurrent` and :class:`Wind` can go anywhere in the stack (they only keep the flow state
that the base env reads).
"""

from asvrl.spec.conditions import DomainRandomizationConfig, FlowSpec, LossOfEffectiveness, PerceptionSpec
from asvrl.transforms.actuation import ActuatorRateLimit, ThrusterLoE
from asvrl.transforms.builder import (
    CONDITIONS,
    NO_RATE_LIMIT,
    PAPER_CONDITIONS,
    RATE_LIMITED,
    AutoResetTransformedEnv,
    Condition,
    condition_transforms,
    load_conditions,
    make_env,
    register_condition,
)
from asvrl.transforms.flow import WaterCurrent, Wind
from asvrl.transforms.observation import CaptureObservation
from asvrl.transforms.obstacles import BeamObservation, RangeBeams, RangeLatency, RangeNoise
from asvrl.transforms.perception import PerceptionNoise
from asvrl.transforms.randomization import DomainRandomization, DynamicsPerturbation
from asvrl.transforms.sensing import LocalizationDelay

__all__ = [
    "ActuatorRateLimit",
    "ThrusterLoE",
    "LocalizationDelay",
    "PerceptionNoise",
    "DomainRandomization",
    "DomainRandomizationConfig",
    "DynamicsPerturbation",
    "WaterCurrent",
    "Wind",
    "FlowSpec",
    "CaptureObservation",
    "RangeBeams",
    "RangeNoise",
    "RangeLatency",
    "BeamObservation",
    "CONDITIONS",
    "PAPER_CONDITIONS",
    "Condition",
    "LossOfEffectiveness",
    "PerceptionSpec",
    "register_condition",
    "load_conditions",
    "condition_transforms",
    "make_env",
    "AutoResetTransformedEnv",
    "RATE_LIMITED",
    "NO_RATE_LIMIT",
]
