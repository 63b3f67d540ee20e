"""System identification of ``VesselParams`` from logs (beyond the paper).

A user with their own boat logs time, thruster commands and the localization's pose and velocity
(:mod:`asvrl.sysid.logs` documents the CSV format), then fits damping, thrust gains, the CG and
optionally mass and yaw inertia with :func:`identify`, through the batched, differentiable
stage-1 dynamics. ``asvrl identify log.csv --out vessel.yaml`` does it from the shell;
``VesselParams.from_yaml("vessel.yaml")`` loads the result into either simulation stage.
"""

from asvrl._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    "DEFAULT_FIT": "names", "PARAMETERS": "names", "IdentificationResult": "fit", "identify": "fit",
    "prediction_error": "fit", "simulate_windows": "fit", "vessel_values": "fit", "with_values": "fit",
    "LOG_COLUMNS": "logs", "ManoeuvreLog": "logs", "random_commands": "logs", "read_log_csv": "logs",
    "simulate_twin_log": "logs", "write_log_csv": "logs",
})  # fmt: skip
