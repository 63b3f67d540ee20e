"""The one stage-2 closed loop: a controller drives the twin at its control rate.

:func:`run_episode` is the loop that the stage-2 evaluation, the search-and-capture missions, the
hardware-in-the-loop twin side and the scenario runner all drive; each adds only its own hooks.
One control step ``k = 0 .. steps``:

1. ``before(k, t)``: the caller's world before the measurement (payload changes, captures, the
   HIL link's datagrams); a string it returns ends the episode there, with nothing recorded.
2. ``m = twin.measured()``, then ``goal = goal_source(t, m)`` (perception, an arbiter, a fixed
   goal); ``None`` ends the episode (``"no_goal"``). Without a ``goal_source`` the controller
   brings its own goal (the HIL runtime across the link) and gets no observation.
3. The observation ``[a_L, a_R, u, v, r, cos beta, sin beta, d]`` from the measurement, the goal and
   the previous command, and ``features(t, m)`` appended when given (a range sensor's beams); the
   sample is recorded.
4. The episode ends at ``k == steps`` (``"time_limit"``), on a hull failure, or when ``stop(k, rec)``
   gives a reason; the last command is then recorded as zero padding.
5. ``command = controller(obs)``, clipped to [-1, 1]. ``None`` sends nothing (the MCU's timeout
   runs); a non-finite command becomes zero thrust, counted and logged. ``twin.step(command)``,
   then ``after(k, command)``.
"""

from __future__ import annotations

import logging
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from asvrl.envs.twin.sim import KingfisherTwin
from asvrl.geometry import goal_in_body

__all__ = ["EpisodeRecord", "run_episode", "observation_from", "as_controller"]

LOG = logging.getLogger("asvrl.twin")
LOG.addHandler(logging.NullHandler())

#: what the record holds per sample (T samples), besides the commands (T entries: the command sent
#: after each sample, zero padding after the last one when the episode stopped there)
SAMPLE_KEYS = ("t", "eta", "nu", "measured_t", "measured_pose", "measured_velocity", "attitude", "goal", "observation",
               "mcu_output", "thrust")  # fmt: skip


def observation_from(pose: np.ndarray, velocity: np.ndarray, goal: np.ndarray, prev_command: np.ndarray) -> np.ndarray:
    """The 8-dim policy input ``[a_L, a_R, u, v, r, cos beta, sin beta, d]`` from measurements."""
    d, beta = goal_in_body(np.asarray(pose, dtype=float), np.asarray(goal, dtype=float))
    d, beta = float(d), float(beta)
    return np.array([prev_command[0], prev_command[1], velocity[0], velocity[1], velocity[2],
                     math.cos(beta), math.sin(beta), d], dtype=np.float32)  # fmt: skip


def as_controller(controller) -> Callable[[np.ndarray], np.ndarray]:
    """``obs [8] -> command [2]`` (NumPy) from a torch module (TorchScript too: called on ``[1, 8]``
    float32 without gradients) or from a NumPy callable (returned as it is)."""
    torch = sys.modules.get("torch")  # a torch module exists only if torch was imported
    if torch is None or not isinstance(controller, torch.nn.Module):
        return controller

    def single(obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return controller(torch.from_numpy(np.asarray(obs, dtype=np.float32)).view(1, -1)).view(2).numpy()

    return single


@dataclass
class EpisodeRecord:
    """What :func:`run_episode` saw: per sample (the first at the start) the time ``t``, the true
    ``eta`` [6] and ``nu`` [6], the measurement's stamp ``measured_t`` and its pose (x, y, psi), velocity (u, v, r) and attitude,
    the ``goal`` given and the ``observation``, the MCU output and thrust [N] before the step;
    per sample the ``command`` sent after it and the ``applied`` MCU output after its step (at the
    end: zero command, the MCU output as it was). ``end``: ``"time_limit"``, ``"no_goal"``, a hull
    failure or the reason a hook gave; ``nonfinite_commands``: controller outputs set to zero."""

    samples: dict[str, list] = field(default_factory=lambda: {k: [] for k in SAMPLE_KEYS})
    command: list = field(default_factory=list)
    applied: list = field(default_factory=list)
    end: str = "time_limit"
    nonfinite_commands: int = 0

    def __len__(self) -> int:
        return len(self.samples["t"])

    def array(self, key: str) -> np.ndarray:
        """One series as an array (``command`` and ``applied`` too)."""
        if key in ("command", "applied"):
            return np.asarray(getattr(self, key), dtype=float).reshape(-1, 2)
        return np.asarray(self.samples[key])


def _record(rec: EpisodeRecord, twin: KingfisherTwin, m: dict, goal, obs) -> None:
    s = rec.samples
    s["t"].append(twin.state.t)
    s["eta"].append(twin.state.eta.copy())
    s["nu"].append(twin.state.nu.copy())
    s["measured_t"].append(m["t"])
    s["measured_pose"].append(m["pose"])
    s["measured_velocity"].append(m["velocity"])
    s["attitude"].append(m["attitude"])
    s["goal"].append(None if goal is None else np.array(goal, dtype=float))
    s["observation"].append(obs)
    s["mcu_output"].append(twin.mcu_output.copy())
    s["thrust"].append(twin.thrust.copy())


def _command(rec: EpisodeRecord, raw) -> np.ndarray | None:
    if raw is None:
        return None
    cmd = np.asarray(raw, dtype=float).reshape(2)
    if not np.all(np.isfinite(cmd)):
        rec.nonfinite_commands += 1
        LOG.warning("the controller gave a non-finite command %s: zero thrust", cmd)
        return np.zeros(2)
    return np.clip(cmd, -1.0, 1.0)


def run_episode(twin: KingfisherTwin, controller: Callable, goal_source: Callable[[float, dict], object] | None,
                steps: int, *, before: Callable[[int, float], str | None] | None = None,
                stop: Callable[[int, EpisodeRecord], str | None] | None = None,
                after: Callable[[int, np.ndarray | None], None] | None = None, prev_command=(0.0, 0.0),
                record_final: bool = True, features: Callable[[float, dict], np.ndarray] | None = None) -> EpisodeRecord:  # fmt: skip
    """Drives ``twin`` (already reset) with ``controller`` for at most ``steps`` control periods.

    Args:
        twin: the stage-2 simulator, reset to the episode's start.
        controller: ``obs [8] -> command [2]`` (see :func:`as_controller`), or, without a
            ``goal_source``, ``None -> command`` (``None``: no command this period).
        goal_source: ``(t, measured) -> goal (x, y)`` or ``None`` to end the episode.
        steps: control periods; the sample after the last one is recorded only with
            ``record_final`` (the episode's end state).
        before, stop, after, features: the caller's hooks (see the module docstring).
        prev_command: the observation's previous command at the start.

    Returns:
        The :class:`EpisodeRecord`.
    """
    if int(steps) < 0:
        raise ValueError(f"run_episode: steps must be >= 0, got {steps}")
    rec = EpisodeRecord()
    prev = np.asarray(prev_command, dtype=float).reshape(2)
    for k in range(int(steps) + 1):
        if k == steps and not record_final:
            return rec
        if before is not None and (reason := before(k, twin.state.t)):
            rec.end = reason
            return rec
        m = twin.measured()
        goal = obs = None
        if goal_source is not None:
            goal = goal_source(twin.state.t, m)
            if goal is None:
                rec.end = "no_goal"
                return rec
            obs = observation_from(m["pose"], m["velocity"], goal, prev)
            if features is not None:
                obs = np.concatenate([obs, np.asarray(features(twin.state.t, m), dtype=np.float32)])
        _record(rec, twin, m, goal, obs)
        reason = "time_limit" if k == steps else twin.failure or (stop(k, rec) if stop is not None else None)
        if reason:
            rec.command.append(np.zeros(2))
            rec.applied.append(twin.mcu_output.copy())
            rec.end = reason
            return rec
        cmd = _command(rec, controller(obs))
        twin.step(cmd)
        rec.command.append(np.full(2, np.nan) if cmd is None else cmd)
        rec.applied.append(twin.mcu_output.copy())
        if cmd is not None:
            prev = cmd
        if after is not None:
            after(k, cmd)
    return rec
