"""The plain-data configuration at the bottom of the library: vessel, task and reward parameters,
the twin's configuration, the evaluation and training conditions, obstacle layouts, and their YAML
round trip.

Nothing here imports torch (test: ``tests/spec/test_layer.py``); every other package reads it and
it reads none of them.
"""

from asvrl.spec.conditions import (
    CONDITIONS,
    FLOW_CONDITIONS,
    NO_RATE_LIMIT,
    PAPER_CONDITIONS,
    RATE_LIMITED,
    AuthorsCodeQuirks,
    Condition,
    DomainRandomizationConfig,
    FlowSpec,
    LossOfEffectiveness,
    PerceptionSpec,
    get_condition,
    load_conditions,
    register_condition,
    save_conditions,
)
from asvrl.spec.io import from_dict, load_yaml, save_yaml, to_dict
from asvrl.spec.obstacles import LAYOUTS, Disc, LayoutSampler, ObstacleLayout, Wall, get_layout
from asvrl.spec.task import RewardWeights, TaskParams
from asvrl.spec.twin import OTTER_ADDED_MASS_RATIOS, MCUConfig, SensorConfig, TwinConfig, WeatherConfig
from asvrl.spec.vessel import (
    BOLLARD_PULL_TABLE,
    PARAM_KEYS,
    HydrostaticParams,
    ThrusterParams,
    VesselParams,
    WindageParams,
)

__all__ = [
    "BOLLARD_PULL_TABLE", "PARAM_KEYS", "ThrusterParams", "WindageParams", "VesselParams", "HydrostaticParams",
    "TaskParams", "RewardWeights", "MCUConfig", "WeatherConfig", "SensorConfig", "TwinConfig",
    "OTTER_ADDED_MASS_RATIOS", "Condition", "DomainRandomizationConfig", "AuthorsCodeQuirks", "LossOfEffectiveness", "PerceptionSpec",
    "FlowSpec", "CONDITIONS", "PAPER_CONDITIONS", "FLOW_CONDITIONS", "RATE_LIMITED", "NO_RATE_LIMIT",
    "register_condition", "get_condition", "load_conditions", "save_conditions", "to_dict", "from_dict",
    "save_yaml", "load_yaml", "Disc", "Wall", "ObstacleLayout", "LayoutSampler", "LAYOUTS", "get_layout",
]  # fmt: skip
