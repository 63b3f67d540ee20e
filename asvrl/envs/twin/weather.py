"""The twin's weather: a surface current and a wind force on the hull, each an Ornstein-Uhlenbeck
process around its mean (:class:`~asvrl.spec.WeatherConfig`), advanced at the MCU's tick."""

from __future__ import annotations

import math

import numpy as np

from asvrl.spec.twin import WeatherConfig

__all__ = ["SurfaceWeather"]


class SurfaceWeather:
    """``current`` (world x, y) [m/s] and ``wind`` (world X, Y [N], N [N m]); zero when disabled."""

    def __init__(self, config: WeatherConfig):
        self.cfg = config
        self.current, self.wind = np.zeros(2), np.zeros(3)

    def reset(self, rng: np.random.Generator) -> None:
        """A start in the stationary spread around the means (draws from ``rng`` when enabled)."""
        w = self.cfg
        self.rng = rng
        self.current = np.array(w.current_mean, dtype=float) if w.enabled else np.zeros(2)
        self.wind = np.zeros(3)
        if w.enabled:
            self.current = self.current + rng.normal(0.0, w.current_std, 2)
            self.wind = rng.normal(0.0, 1.0, 3) * np.array([w.wind_force_std, w.wind_force_std, w.wind_moment_std])

    def step(self, dt: float) -> None:
        w = self.cfg
        if not w.enabled:
            return

        def ou(x, mean, std, tau):  # exact discretisation of dx = -(x - mean) / tau dt + ...
            a = math.exp(-dt / tau)
            return mean + a * (x - mean) + std * math.sqrt(1 - a * a) * self.rng.normal(size=np.shape(x))

        self.current = ou(self.current, np.asarray(w.current_mean), w.current_std, w.current_tau)
        self.wind[:2] = ou(self.wind[:2], 0.0, w.wind_force_std, w.wind_force_tau)
        self.wind[2] = ou(self.wind[2], 0.0, w.wind_moment_std, w.wind_moment_tau)
