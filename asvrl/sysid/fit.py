"""Identification of ``VesselParams`` from manoeuvre logs through the differentiable stage-1 model.

Method (prediction-error identification over short windows, a form of multiple shooting):

1. Every log is cut into windows of ``window_steps`` control periods, one starting every
   ``stride`` periods. Each window starts from the *measured* state (x, y, psi, u, v, r) at its
   first row, so an error in the model cannot accumulate over a whole log.
2. All windows of all logs run as one batch through :func:`asvrl.envs.dynamics.integrate`, the
   exact stage-1 integrator (semi-implicit Euler at ``physics_dt``, ``decimation`` substeps per
   row), driven by the logged commands (slew-limited first when ``slew_rate`` is given, as the
   boat's MCU does).
3. The loss is the sum of squared, noise-normalised residuals of the predicted against the
   measured state at every row of every window (``scales``: one standard deviation of each
   channel). It is minimised over the chosen parameters with L-BFGS (torch autograd, float64).
4. Uncertainty: the Gauss-Newton approximation at the optimum, cov = s^2 (J^T J)^-1 with J the
   Jacobian of the normalised residuals and s^2 their mean square per degree of freedom. The
   residuals inside a window are correlated, so read these as lower bounds.

Parameters by name (:data:`PARAMETERS`): ``d_lin_u``, ``d_lin_v``, ``d_lin_r``, ``d_quad_u``,
``d_quad_v``, ``d_quad_r`` (diagonal damping), ``gain_left``, ``gain_right`` (thrust gains),
``rev_left``, ``rev_right`` (each thruster's reverse thrust, a factor on its table at negative
commands relative to the prior's: fitted apart, they give each thruster its own table,
``ThrusterParams.table`` / ``table_right``), ``cog_x``, ``cog_y`` (centre of gravity), ``mass``,
``izz`` (rigid-body inertia; in a model
without added mass these absorb it: fitted, they are the effective surge-sway mass and yaw
inertia). Masses and thrust gains scale every force together, so ``mass`` cannot be fitted with
both gains (``ValueError``); fix one (the default fits the gains and keeps the mass).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import torch

from asvrl.envs import dynamics as fd
from asvrl.geometry.tensor import wrap_angle
from asvrl.spec import VesselParams
from asvrl.sysid.logs import ManoeuvreLog
from asvrl.sysid.names import DEFAULT_FIT, PARAMETERS

__all__ = ["PARAMETERS", "DEFAULT_FIT", "IdentificationResult", "identify", "simulate_windows", "vessel_values",
           "with_values", "prediction_error"]  # fmt: skip

_NONNEG = {"d_lin_u", "d_lin_v", "d_lin_r", "d_quad_u", "d_quad_v", "d_quad_r", "gain_left", "gain_right", "rev_left",
           "rev_right"}  # fmt: skip
_POSITIVE = {"mass", "izz"}


def bounded_values(th: torch.Tensor, fit: tuple[str, ...], scale: dict, base: dict) -> dict[str, torch.Tensor]:
    """The parameters of the scaled search point ``th``: damping, thrust gains and the reverse
    factors kept >= 0, mass and inertia > 0 (the fit never leaves what a boat can be)."""
    vals = {k: torch.tensor(float(x), dtype=torch.float64) for k, x in base.items()}
    for i, n in enumerate(fit):
        x = th[i] * scale[n]
        if n in _NONNEG:
            x = x.clamp_min(0.0)
        elif n in _POSITIVE:
            x = x.clamp_min(1e-3 * scale[n])
        vals[n] = x
    return vals


def vessel_values(v: VesselParams) -> dict[str, float]:
    """The :data:`PARAMETERS` of a vessel."""
    dl, dq = v.planar_linear_damping, v.planar_quadratic_damping
    return {"d_lin_u": dl[0], "d_lin_v": dl[1], "d_lin_r": dl[2], "d_quad_u": dq[0], "d_quad_v": dq[1],
            "d_quad_r": dq[2], "gain_left": v.thrust_gain[0], "gain_right": v.thrust_gain[1], "cog_x": v.cog[0],
            "cog_y": v.cog[1], "mass": v.mass, "izz": v.izz, "rev_left": 1.0, "rev_right": 1.0}  # fmt: skip


def with_values(v: VesselParams, values: dict[str, float]) -> VesselParams:
    """``v`` with the named :data:`PARAMETERS` replaced (the 6-DOF entries it does not fit kept)."""
    p = {**vessel_values(v), **{k: float(x) for k, x in values.items()}}
    dl, dq = list(v.linear_damping), list(v.quadratic_damping)
    dl[0], dl[1], dl[5] = p["d_lin_u"], p["d_lin_v"], p["d_lin_r"]
    dq[0], dq[1], dq[5] = p["d_quad_u"], p["d_quad_v"], p["d_quad_r"]
    out = replace(v, mass=p["mass"], izz=p["izz"], cog=(p["cog_x"], p["cog_y"], v.cog[2]), linear_damping=tuple(dl),
                  quadratic_damping=tuple(dq), thrust_gain=(p["gain_left"], p["gain_right"]))  # fmt: skip
    if p["rev_left"] == 1.0 and p["rev_right"] == 1.0:
        return out
    left, right = (np.asarray(t, dtype=float) for t in v.thrusters.tables)
    neg = np.linspace(-1.0, 1.0, len(left)) < 0  # the reverse half of each table, scaled by its factor
    tl = tuple(float(x) for x in np.where(neg, left * p["rev_left"], left))
    tr = tuple(float(x) for x in np.where(neg, right * p["rev_right"], right))
    return replace(out, thrusters=replace(v.thrusters, table=tl, table_right=tr))


def applied_commands(cmd: np.ndarray, dt: float, decimation: int, slew_rate: float | None = None,
                     tick_hz: float | None = None) -> np.ndarray:  # fmt: skip
    """What the thrusters ran on at each physics substep, ``[T, decimation, 2]``.

    Without ``slew_rate`` the logged command itself, held over its row. With it, a slew-limited
    MCU that starts at rest (0) at the first row: at every tick (``tick_hz``; default one tick per
    row, the stage-1 rate limiter) its output moves toward the latest command by at most
    ``slew_rate / tick_hz``; ticks are aligned with the rows (the Kingfisher's MCU: 20 Hz).
    """
    t_n = len(cmd)
    if slew_rate is None:
        return np.repeat(cmd[:, None, :], decimation, axis=1)
    tick = dt if tick_hz is None else 1.0 / tick_hz
    step, sub = slew_rate * tick, dt / decimation
    out, prev, next_tick = np.empty((t_n, decimation, cmd.shape[1])), np.zeros(cmd.shape[1]), 0.0
    for k in range(t_n):
        for i in range(decimation):
            now = k * dt + i * sub
            while next_tick <= now + 1e-9:
                prev = prev + np.clip(cmd[k] - prev, -step, step)
                next_tick += tick
            out[k, i] = prev
    return out


def _windows(logs: Sequence[ManoeuvreLog], window_steps: int, stride: int, slew_rate: float | None,
             tick_hz: float | None, decimation: int):  # fmt: skip
    """Batched windows: start states [W, 6], commands [W, K, decimation, 2], targets [W, K, 6]."""
    x0, cmds, targets = [], [], []
    for log in logs:
        applied = applied_commands(log.command, log.dt, decimation, slew_rate, tick_hz)
        state = np.column_stack((log.pose, log.velocity))
        for s in range(0, len(log) - window_steps, stride):
            x0.append(state[s])
            cmds.append(applied[s : s + window_steps])
            targets.append(state[s + 1 : s + 1 + window_steps])
    if not x0:
        raise ValueError(f"no window of {window_steps} steps fits in the logs (lengths {[len(g) for g in logs]})")
    f = torch.float64
    return torch.tensor(np.array(x0), dtype=f), torch.tensor(np.array(cmds), dtype=f), torch.tensor(np.array(targets), dtype=f)


def simulate_windows(values: dict[str, torch.Tensor], x0: torch.Tensor, commands: torch.Tensor, vessel: VesselParams,
                     physics_dt: float, decimation: int) -> torch.Tensor:  # fmt: skip
    """The stage-1 model's prediction ``[W, K, 6]`` of every window from its start state ``x0``
    [W, 6] under ``commands`` [W, K, decimation, 2] (per substep, :func:`applied_commands`), with
    the parameters ``values`` (scalar tensors by name)."""
    w = x0.shape[0]
    f = x0.dtype
    one = torch.ones(w, dtype=f)
    col = {k: v * one for k, v in values.items()}
    coef = fd.planar_coefficients(col["mass"], col["izz"], col["cog_x"], col["cog_y"],
                                  torch.stack((col["d_lin_u"], col["d_lin_v"], col["d_lin_r"]), -1),
                                  torch.stack((col["d_quad_u"], col["d_quad_v"], col["d_quad_r"]), -1),
                                  )._replace(coupled=True)  # fmt: skip (the CG terms stay in the graph at CG = CO)
    table = torch.tensor(vessel.thrusters.table_array(), dtype=f)
    xy = torch.tensor(vessel.thrusters.positions, dtype=f)
    gain = torch.stack((col["gain_left"], col["gain_right"]), -1)
    eta, nu = x0[:, :3], x0[:, 3:]
    out = []
    thrust = fd.thrust_from_command(commands, table) * gain.view(w, 1, 1, 2)
    if "rev_left" in col:  # each side's reverse thrust (the tables are 0 at command 0: the same as scaling its entries)
        rev = torch.stack((col["rev_left"], col["rev_right"]), -1).view(w, 1, 1, 2)
        thrust = torch.where(commands < 0, thrust * rev, thrust)
    tau = fd.thruster_wrench(thrust, xy)  # [W, K, decimation, 3]
    for k in range(commands.shape[1]):
        for i in range(decimation):
            eta, nu = fd.integrate(eta, nu, tau[:, k, i], coef, physics_dt, 1, wrap_yaw=False)
        out.append(torch.cat((eta, nu), -1))
    return torch.stack(out, 1)


def _residuals(pred: torch.Tensor, target: torch.Tensor, scales: torch.Tensor) -> torch.Tensor:
    e = pred - target
    e = torch.cat((e[..., :2], wrap_angle(e[..., 2:3]), e[..., 3:]), -1)
    return (e / scales).reshape(-1)


def _gauss_newton_std(residual, th: torch.Tensor, r1: torch.Tensor, fit: Sequence[str]):
    """Standard deviations of the scaled parameters, s^2 (J^T J)^-1 at the optimum, and which
    parameters sit at a bound (a damping at 0: no gradient, no std; the rest computed without them)."""
    jac = torch.autograd.functional.jacobian(residual, th, vectorize=True, strategy="forward-mode")
    s2 = float(r1.pow(2).sum()) / max(r1.numel() - len(fit), 1)
    at_bound = [n in _NONNEG and float(th[i]) <= 0.0 for i, n in enumerate(fit)]
    free = [i for i, b in enumerate(at_bound) if not b]
    std_t = torch.full((len(fit),), float("nan"), dtype=torch.float64)
    # a parameter the residuals do not depend on (no excitation in the logs) has no std: NaN, not 0
    norms = jac.norm(dim=0)
    free = [i for i in free if float(norms[i]) > 1e-9 * max(float(norms.max()), 1.0)]
    if free:
        j = jac[:, free]
        cov = s2 * torch.linalg.pinv(j.T @ j, hermitian=True)
        std_t[free] = cov.diagonal().clamp_min(0).sqrt()
    return std_t, at_bound


@dataclass
class IdentificationResult:
    """What :func:`identify` found.

    Attributes:
        vessel: the identified ``VesselParams`` (unfitted fields from the prior).
        values: fitted parameter values by name; std: their Gauss-Newton standard deviations
            (NaN for a parameter the fit left at its bound, e.g. a damping at 0: ``at_bound``).
        prior: the starting values of the fitted parameters.
        rms_before, rms_after: per-channel RMS prediction error over the windows (x, y, psi, u, v,
            r in SI units) with the prior and with the fit.
        windows: number of windows; iterations: L-BFGS iterations run.
    """

    vessel: VesselParams
    values: dict[str, float]
    std: dict[str, float]
    prior: dict[str, float]
    rms_before: list[float]
    rms_after: list[float]
    windows: int
    iterations: int
    at_bound: list[str] = field(default_factory=list)
    config: dict = field(default_factory=dict)


def prediction_error(vessel: VesselParams, logs: Sequence[ManoeuvreLog], window_steps: int = 100, stride: int = 50,
                     slew_rate: float | None = None, tick_hz: float | None = None, physics_dt: float = 0.02,
                     decimation: int = 5) -> dict[str, float]:  # fmt: skip
    """Open-loop error of ``vessel`` on ``logs``: each window of ``window_steps`` rows simulated from
    its measured start; returns RMS position error [m], heading error [rad] and surge/yaw-rate errors,
    over all rows of all windows, and the mean final position error."""
    x0, cmds, target = _windows(logs, window_steps, stride, slew_rate, tick_hz, decimation)
    vals = {k: torch.tensor(float(x), dtype=torch.float64) for k, x in vessel_values(vessel).items()}
    with torch.no_grad():
        pred = simulate_windows(vals, x0, cmds, vessel, physics_dt, decimation)
    e = pred - target
    pos = torch.linalg.norm(e[..., :2], dim=-1)
    psi = wrap_angle(e[..., 2])
    return {"position_rms": float(pos.pow(2).mean().sqrt()), "final_position_mean": float(pos[:, -1].mean()),
            "heading_rms": float(psi.pow(2).mean().sqrt()), "surge_rms": float(e[..., 3].pow(2).mean().sqrt()),
            "yaw_rate_rms": float(e[..., 5].pow(2).mean().sqrt())}  # fmt: skip


def _parameter_scales(base: dict[str, float], fit) -> dict[str, float]:
    """The optimiser works on parameters / scale, each of order one."""
    return {n: (max(abs(base[n]), 1.0) if n.startswith("d_") else 0.05 if n.startswith("cog") else
                abs(base[n]) if n in _POSITIVE else 1.0) for n in fit}  # fmt: skip


def _warn_undetermined(names: list[str]) -> None:
    if names:
        warnings.warn(f"identify: {names} not determined by these logs (no standard deviation: the logs do not "
                      "excite them; add manoeuvres)", stacklevel=3)  # fmt: skip


def _check_arguments(logs, fit: tuple[str, ...], window_steps: int, stride: int, slew_rate, tick_hz,
                     physics_dt: float, decimation: int) -> None:  # fmt: skip
    unknown = [n for n in fit if n not in PARAMETERS]
    if unknown:
        raise KeyError(f"unknown parameter(s) {unknown}; identifiable: {list(PARAMETERS)}")
    if len(set(fit)) != len(fit) or not fit:
        raise ValueError(f"fit must name each parameter once, got {fit}")
    if "mass" in fit and {"gain_left", "gain_right"} <= set(fit):
        raise ValueError("mass and both thrust gains scale every force together: fix one of them")
    if window_steps < 2 or stride < 1:
        raise ValueError(f"window_steps must be >= 2 and stride >= 1, got {window_steps}, {stride}")
    for name, value in (("slew_rate", slew_rate), ("tick_hz", tick_hz)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))
                                  or not math.isfinite(value) or value <= 0):  # fmt: skip
            raise ValueError(f"identify: {name} must be None or a positive finite number, got {value!r}")
    for log in logs:
        if abs(log.dt - physics_dt * decimation) > 1e-6:
            raise ValueError(f"log period {log.dt} s != physics_dt * decimation = {physics_dt * decimation} s")


def identify(
    logs: Sequence[ManoeuvreLog],
    prior: VesselParams | None = None,
    fit: Sequence[str] = DEFAULT_FIT,
    window_steps: int = 30,
    stride: int = 10,
    slew_rate: float | None = None,
    tick_hz: float | None = None,
    physics_dt: float = 0.02,
    decimation: int = 5,
    scales: Sequence[float] = (0.02, 0.02, 0.01, 0.03, 0.03, 0.01),
    max_iterations: int = 200,
) -> IdentificationResult:
    """Fits the parameters ``fit`` of ``prior`` (default nominal Kingfisher) to ``logs``.

    Args:
        logs: :class:`~asvrl.sysid.ManoeuvreLog` s, their period ``physics_dt * decimation``.
        fit: names from :data:`PARAMETERS`.
        window_steps, stride: window length and spacing in rows.
        slew_rate: the MCU's slew [1/s] between the logged commands and the thrusters (the
            Kingfisher's: 1.0; its output taken to start at rest, 0, at the log's first row), or
            ``None`` when the log holds what the thrusters ran on.
        tick_hz: the MCU's tick rate (Kingfisher: 20 Hz; default one tick per row).
        scales: one std of each residual channel (x, y [m], psi [rad], u, v [m/s], r [rad/s]).
        max_iterations: L-BFGS iterations at most.
    """
    prior = prior or VesselParams()
    fit = tuple(fit)
    _check_arguments(logs, fit, window_steps, stride, slew_rate, tick_hz, physics_dt, decimation)
    x0, cmds, target = _windows(logs, window_steps, stride, slew_rate, tick_hz, decimation)
    sc = torch.tensor(scales, dtype=torch.float64)
    base = vessel_values(prior)
    scale = _parameter_scales(base, fit)
    theta = torch.tensor([base[n] / scale[n] for n in fit], dtype=torch.float64, requires_grad=True)

    def values_of(th: torch.Tensor) -> dict[str, torch.Tensor]:
        return bounded_values(th, fit, scale, base)

    def residual(th: torch.Tensor) -> torch.Tensor:
        return _residuals(simulate_windows(values_of(th), x0, cmds, prior, physics_dt, decimation), target, sc)

    with torch.no_grad():
        r0 = residual(theta)
    opt = torch.optim.LBFGS([theta], lr=1.0, max_iter=max_iterations, tolerance_grad=1e-9, tolerance_change=1e-12,
                            history_size=20, line_search_fn="strong_wolfe")  # fmt: skip
    n_eval = [0]

    def closure():
        opt.zero_grad()
        loss = 0.5 * residual(theta).pow(2).mean()
        loss.backward()
        n_eval[0] += 1
        return loss

    opt.step(closure)
    th = theta.detach()
    with torch.no_grad():
        r1 = residual(th)
    std_t, at_bound = _gauss_newton_std(residual, th, r1, fit)
    fitted = {n: float(v) for n, v in values_of(th).items() if n in fit}
    std = {n: float(std_t[i]) * scale[n] for i, n in enumerate(fit)}
    _warn_undetermined([n for n, b in zip(fit, at_bound) if not b and not math.isfinite(std[n])])

    rms = lambda r: (r.view(-1, 6).pow(2).mean(0).sqrt() * sc).tolist()  # noqa: E731  per channel, in units

    return IdentificationResult(
        vessel=with_values(prior, fitted), values=fitted, std=std, prior={n: base[n] for n in fit},
        rms_before=rms(r0), rms_after=rms(r1), windows=int(x0.shape[0]), iterations=n_eval[0],
        at_bound=[n for n, b in zip(fit, at_bound) if b],
        config={"fit": list(fit), "window_steps": window_steps, "stride": stride, "slew_rate": slew_rate,
                "tick_hz": tick_hz, "physics_dt": physics_dt, "decimation": decimation, "scales": list(scales)},
    )  # fmt: skip
