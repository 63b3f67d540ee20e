"""Stage 2: the independent higher-fidelity twin (6-DOF NumPy model, MCU, weather, sensors)."""

from asvrl.envs.twin.episode import EpisodeRecord, as_controller, observation_from, run_episode
from asvrl.envs.twin.gym_env import KingfisherTwinEnv
from asvrl.envs.twin.scenario import Scenario, run_scenario, torchscript_controller
from asvrl.envs.twin.setup import TwinSetup, twin_setup
from asvrl.envs.twin.sim import KingfisherTwin, TwinState
from asvrl.spec.twin import OTTER_ADDED_MASS_RATIOS, MCUConfig, SensorConfig, TwinConfig, WeatherConfig

__all__ = [
    "TwinSetup",
    "twin_setup",
    "KingfisherTwin",
    "KingfisherTwinEnv",
    "run_episode",
    "EpisodeRecord",
    "as_controller",
    "Scenario",
    "run_scenario",
    "observation_from",
    "torchscript_controller",
    "TwinConfig",
    "MCUConfig",
    "WeatherConfig",
    "SensorConfig",
    "TwinState",
    "OTTER_ADDED_MASS_RATIOS",
]
