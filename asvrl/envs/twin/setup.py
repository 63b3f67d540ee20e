"""Stage-2 builder of the conditions of :mod:`asvrl.spec.conditions`: the twin's configuration.

The same :class:`~asvrl.spec.conditions.Condition` objects that :func:`asvrl.transforms.make_env` turns
into the stage-1 transform stack become here the twin's own mechanisms: the MCU's slew limit, loss
of effectiveness on the commands the MCU receives, the sensor model's localization delay, the
simulated perception's pixel noise and pitch bias, every dynamics override (mass, yaw inertia,
CoG, linear and quadratic damping, thrust gains, the external wrench), and a fixed water current
and wind (the weather's mean current and mean wind velocity, on top of its own OU weather). What the
twin cannot represent (domain randomization, a flow range, drifting goals, a policy period that is
not a multiple of its physics step) raises ``ValueError``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

from asvrl.spec.conditions import Condition, PerceptionSpec, get_condition
from asvrl.spec.twin import TwinConfig

__all__ = ["TwinSetup", "twin_setup"]

#: the twin's 6-DOF index of each planar (u, v, r) entry
_PLANAR = (0, 1, 5)


@dataclass
class TwinSetup:
    """What a condition means for the twin.

    Attributes:
        config: the twin configuration.
        payload: :meth:`KingfisherTwin.set_payload` keywords applied (resettled) at reset.
        perception: the simulated perception of the goal (stage 2 always perceives its goal).
    """

    config: TwinConfig
    payload: dict[str, Any] = field(default_factory=dict)
    perception: PerceptionSpec = field(default_factory=PerceptionSpec)


def _six(planar: list) -> list:
    """A planar (u, v, r) override (``None`` entries: nominal) as the twin's 6-vector."""
    out: list = [None] * 6
    for i, val in zip(_PLANAR, planar):
        out[i] = val
    return out


def _payload(dyn: dict[str, Any], cfg: TwinConfig) -> tuple[TwinConfig, dict[str, Any]]:
    payload: dict[str, Any] = {}
    v = cfg.vessel
    for key, val in dyn.items():
        if key == "mass":
            payload["mass"] = float(val)
        elif key == "izz":
            payload["izz"] = float(val)
        elif key == "cog":
            payload["cog_xy"] = tuple(v.cog[i] if x is None else float(x) for i, x in enumerate(val))
        elif key in ("linear_damping", "quadratic_damping"):
            payload[key] = _six(val)
        elif key == "thrust_gain":
            cfg = replace(cfg, thrust_gain=tuple(cfg.thrust_gain[i] if x is None else float(x) for i, x in enumerate(val)))
        elif key == "external_wrench":
            w = tuple(cfg.external_wrench[i] if x is None else float(x) for i, x in enumerate(val))
            cfg = replace(cfg, external_wrench=w)
        else:  # a PARAM_KEYS name added without a stage-2 meaning
            raise ValueError(f"stage 2 cannot represent the dynamics override {key!r}")
    return cfg, payload


def twin_setup(condition: str | Condition, base: TwinConfig | None = None) -> TwinSetup:
    """The twin configuration, payload and perception of a condition (a name or the object)."""
    c = get_condition(condition)
    if c.randomization is not None:
        raise ValueError(f"condition {c.name!r}: stage 2 has no domain randomization (a training condition?)")
    if c.quirks is not None and c.quirks.active:
        raise ValueError(f"condition {c.name!r}: stage 2 cannot run the authors' code quirks (a training condition)")
    cfg = base if base is not None else TwinConfig()
    if c.task is not None and abs(c.task.control_dt - cfg.control_dt) > 1e-12:
        k = c.task.control_dt / cfg.physics_dt
        if abs(k - round(k)) > 1e-9:
            raise ValueError(f"condition {c.name!r}: policy period {c.task.control_dt} s is not a multiple of the "
                             f"twin's physics step {cfg.physics_dt} s")  # fmt: skip
        cfg = replace(cfg, control_dt=c.task.control_dt)
    slew = math.inf if c.rate_limit is None else c.rate_limit  # the boat's MCU always runs; None: no slew limit
    cfg = replace(cfg, mcu=replace(cfg.mcu, slew_per_s=slew))
    if c.delay_s:
        cfg = replace(cfg, sensors=replace(cfg.sensors, delay_s=c.delay_s))
    if c.loe is not None:
        cfg = replace(cfg, loss_of_effectiveness=c.loe.factors)
    cfg, payload = _payload(c.dynamics, cfg)
    if c.flow is not None and (c.flow.has_current or c.flow.has_wind or c.flow.goal_drift):
        f = c.flow
        if f.goal_drift:
            raise ValueError(f"condition {c.name!r}: stage 2's goals do not drift (goal_drift {f.goal_drift})")
        if not cfg.weather.enabled:
            raise ValueError(f"condition {c.name!r} has a current or wind but the twin's weather is disabled")
        try:
            current, wind = f.current_vector(), f.wind_vector()
        except ValueError as e:
            raise ValueError(f"condition {c.name!r}: stage 2 takes a fixed current and wind: {e}") from None
        # the condition's mean flow, on top of the twin's own OU weather (its variation and gusts)
        mean = tuple(a + b for a, b in zip(cfg.weather.current_mean, current))
        air = tuple(a + b for a, b in zip(cfg.weather.wind_velocity, wind))
        cfg = replace(cfg, weather=replace(cfg.weather, current_mean=mean, wind_velocity=air))
    return TwinSetup(cfg, payload, c.perception if c.perception is not None else PerceptionSpec())
