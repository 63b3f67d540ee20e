"""System identification of ``VesselParams`` from logs (beyond the paper).

A user with their own boat logs time, thruster commands and the localization's pose and velocity
(:mod:`asvrl.sysid.logs` documents the CSV format), then fits damping, thrust gains, the CG and
optionally mass and yaw inertia with :func:`identify`, through the batched, differentiable
stage-1 dynamics. ``recipes/identify.py log.csv --out vessel.yaml`` does it from the shell;
``VesselParams.from_yaml("vessel.yaml")`` loads the result into either simulation stage.
"""

from asvrl.sysid.fit import (
    DEFAULT_FIT,
    PARAMETERS,
    IdentificationResult,
    identify,
    prediction_error,
    simulate_windows,
    vessel_values,
    with_values,
)
from asvrl.sysid.logs import LOG_COLUMNS, ManoeuvreLog, random_commands, read_log_csv, simulate_twin_log, write_log_csv

__all__ = [
    "DEFAULT_FIT",
    "PARAMETERS",
    "IdentificationResult",
    "identify",
    "prediction_error",
    "simulate_windows",
    "vessel_values",
    "with_values",
    "LOG_COLUMNS",
    "ManoeuvreLog",
    "random_commands",
    "read_log_csv",
    "simulate_twin_log",
    "write_log_csv",
]
