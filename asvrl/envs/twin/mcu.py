"""The Kingfisher's motor controller as the twin emulates it: its own tick, a slew limit, and a
command timeout (no command for ``timeout_s``: the target drops to zero)."""

from __future__ import annotations

import numpy as np

from asvrl.spec.twin import MCUConfig

__all__ = ["MotorController"]


class MotorController:
    """``target`` is the latest command received, ``output`` what the thrusters run on.

    Disabled (``MCUConfig(enabled=False)``), a command becomes the output at once; the tick clock
    still runs (the twin's slow weather update keeps its rate).
    """

    def __init__(self, config: MCUConfig):
        self.cfg = config
        self.reset(np.zeros(2), 0.0)

    def reset(self, output, t: float) -> None:
        """Output ``output`` at time ``t``, as if it had just been commanded; the first tick at ``t``
        plus the configured phase."""
        self.output = np.asarray(output, dtype=float).copy()
        self.target = self.output.copy()
        self.last_command_t = t
        self.next_tick = t + (self.cfg.phase_s if self.cfg.enabled else 0.0)

    def receive(self, command: np.ndarray, t: float) -> None:
        """A (finite, in-range) command arrives at ``t``."""
        self.last_command_t = t
        if self.cfg.enabled:
            self.target = command
        else:
            self.output = command

    def due(self, t: float) -> bool:
        return t + 1e-9 >= self.next_tick

    def tick(self, t: float) -> None:
        """One tick at ``t``: the timeout, then the output slews toward the target by at most
        ``slew_per_s / tick_hz``; the next tick is one period later."""
        mc = self.cfg
        if mc.enabled:
            if t - self.last_command_t > mc.timeout_s + 1e-9:
                self.target = np.zeros(2)
            step = mc.slew_per_s / mc.tick_hz
            self.output = self.output + np.clip(self.target - self.output, -step, step)
        self.next_tick += 1.0 / mc.tick_hz
