"""Search-and-capture missions on the twin: coverage tour, perception, arbitration, capture.

:func:`run_mission` closes the paper's loop on the stage-2 twin (6-DOF hull, MCU at its tick,
weather, RTK/IMU sensors) at the policy's 10 Hz: the perception turns the programmed targets into
detections, the arbiter turns detections and the tour into one point goal, and the controller
(any callable observation [8] -> command [2]: a TorchScript ``policy.pt`` through
:func:`asvrl.envs.twin.torchscript_controller`, or a hand-written controller) steers to it.
Targets drift with the twin's surface current plus a leeway, and are captured when they enter
the net opening between the hulls (:data:`NET_OPENING`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from asvrl.envs.twin import KingfisherTwin, TwinConfig, WeatherConfig, as_controller, run_episode, twin_setup
from asvrl.geometry import world_to_body
from asvrl.integration.net import NET_OPENING, in_net
from asvrl.integration.waypoints import lawnmower
from asvrl.perception import CameraModel
from asvrl.perception.simulated import make_perception
from asvrl.spec.conditions import get_condition

__all__ = ["NET_OPENING", "in_net", "Mission", "MissionResult", "run_mission", "small_area", "large_area",
           "FAILURE_MODES", "NEAR_MISS_M", "PURSUIT_GRACE_S", "Targets", "mission_twin"]  # fmt: skip

#: failure modes counted per mission: a pursuit that ended without a capture while the target was
#: in view and another target was chosen (goal switch), while it was out of view (lost at the
#: field-of-view edge), or in view but no longer chosen (it left the eligible region); targets
#: recovered by hand after drifting out of the area; targets never captured autonomously (the
#: paper's manual captures: those recovered plus those left at the end); and near misses, pursuits
#: abandoned without a capture after the boat's centre came within :data:`NEAR_MISS_M` of the
#: target (each is also one of the first three).
FAILURE_MODES = ("goal_switches", "lost_at_fov_edge", "left_eligible_region", "left_area", "never_captured",
                 "near_misses")  # fmt: skip

#: a pursuit that came this close [m] to its target and ended without a capture is a near miss
NEAR_MISS_M = 1.0
#: an ended pursuit counts as a failure only when its target is not captured within this time [s]
PURSUIT_GRACE_S = 3.0


@dataclass
class Mission:
    """What a search-and-capture run does.

    Attributes:
        name: a label (``runs.csv``'s experiment).
        area: (x_min, y_min, x_max, y_max) of the search area [m].
        waypoints: the coverage tour ``[K, 2]`` (see :func:`asvrl.integration.lawnmower`).
        laps: rounds of the tour before it is over.
        targets: target positions ``[M, 2]`` in deployment order.
        max_active: at most this many targets float at once; each capture deploys the next one
            (the paper's E3 redeployment). ``None``: all at once.
        leeway: a constant world drift (x, y) [m/s] of the targets on top of the surface current
            (a steady wind on a bottle's dry part).
        windage: the targets' drift per newton of the twin's (gusting) wind force on the hull
            [m/s per N], so the bottles and the boat feel the same gusts (0: none).
        weather: the twin's weather (``None``: calm water, as the paper's simulation runs).
        condition: the condition whose actuation, sensing and perception the twin gets.
        start_pose: (x, y, psi) of the boat.
        time_limit_s: the mission stops here.
        capture_radius: ``None`` (default): a target is captured when it enters :data:`NET_OPENING`.
            A number [m]: the authors' Gazebo rule instead (their simulated waste is removed when
            the boat's centre comes within ``distance_threshold`` = 0.10 m of it).
        recovery_margin: a target that drifts farther than this outside the area is recovered by
            hand (the paper's RC takeover for bottles that left the operational region): it leaves
            the water, counts as a manual capture, and the next target is deployed [m]. ``None``:
            never.
        stop_when_all_captured: end at the last capture (an oracle the boat does not have; the
            default ends the mission when the tour is over and nothing eligible is left, as the
            field runs did).
    """

    name: str
    area: tuple[float, float, float, float]
    waypoints: np.ndarray
    targets: np.ndarray
    laps: int = 1
    max_active: int | None = None
    leeway: tuple[float, float] = (0.0, 0.0)
    windage: float = 0.0
    weather: WeatherConfig | None = None
    condition: str = "01-Ideal"
    start_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    time_limit_s: float = 3600.0
    capture_radius: float | None = None
    recovery_margin: float | None = 3.0
    stop_when_all_captured: bool = False

    def __post_init__(self) -> None:
        self.waypoints = np.asarray(self.waypoints, dtype=float).reshape(-1, 2)
        self.targets = np.asarray(self.targets, dtype=float).reshape(-1, 2)
        for key in ("waypoints", "targets"):
            if not np.all(np.isfinite(getattr(self, key))):
                raise ValueError(f"Mission {self.name!r}: {key} must be finite")
        if int(self.laps) < 1:
            raise ValueError(f"Mission {self.name!r}: laps must be >= 1, got {self.laps}")
        if len(self.waypoints) == 0:
            raise ValueError(f"Mission {self.name!r}: needs at least one waypoint")
        if self.max_active is not None and self.max_active < 1:
            raise ValueError(f"Mission {self.name!r}: max_active must be >= 1 or None, got {self.max_active}")
        if len(self.leeway) != 2 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in self.leeway):
            raise ValueError(f"Mission {self.name!r}: leeway must be two finite numbers (x, y) [m/s], got {self.leeway}")
        if not (math.isfinite(self.windage) and self.windage >= 0):
            raise ValueError(f"Mission {self.name!r}: windage must be finite and >= 0, got {self.windage}")
        if not (math.isfinite(self.time_limit_s) and self.time_limit_s > 0):
            raise ValueError(f"Mission {self.name!r}: time_limit_s must be positive, got {self.time_limit_s}")
        if self.capture_radius is not None and not (math.isfinite(self.capture_radius) and self.capture_radius > 0):
            raise ValueError(
                f"Mission {self.name!r}: capture_radius must be positive or None, got {self.capture_radius}"
            )
        x0, y0, x1, y1 = self.area
        if not (x1 > x0 and y1 > y0):
            raise ValueError(f"Mission {self.name!r}: area must be (x_min, y_min, x_max, y_max), got {self.area}")


def small_area(spacing: float = 5.0) -> tuple[tuple[float, float, float, float], np.ndarray]:
    """The paper's Small area, 5 x 10 m (length along x), and its lawnmower tour."""
    return (0.0, 0.0, 10.0, 5.0), lawnmower(5.0, 10.0, spacing)


def large_area(spacing: float = 5.0) -> tuple[tuple[float, float, float, float], np.ndarray]:
    """The paper's Large area, 15 x 30 m (length along x), and its lawnmower tour."""
    return (0.0, 0.0, 30.0, 15.0), lawnmower(15.0, 30.0, spacing)


@dataclass
class MissionResult:
    """A mission's outcome.

    Attributes:
        mission, arbiter, perception: labels. targets_total: targets deployed.
        captured: targets captured autonomously; capture_times [s] per target (NaN: never).
        time_s: mission time: from the start to the end of the tour (or to the last capture with
            ``stop_when_all_captured``) [s].
        distance_m: distance travelled (true positions) [m].
        t, pose [T, 3], goal [T, 2], source [T]: the trajectory at the control rate.
        target_paths: per target, its positions [n, 2] while it floated (drift).
        events: the event log, dicts with ``t`` and ``kind`` (``"detection"``, ``"goal"``,
            ``"capture"``, ``"deploy"``, ``"waypoint"``, ``"switch"``, ``"recovered"``).
        failures: counts of :data:`FAILURE_MODES`.
        detections: per detection (t, target, true range [m], error [m], world x, y [m]) [n, 6]
            (target -1: none).
        frames: per frame and target in the camera's view (t, target, range, detected) [n, 4].
        end: why it stopped (``"no_targets_left"``: every target captured or recovered, with
            ``stop_when_all_captured``; ``"tour_done"``, ``"time_limit"``, or a hull failure).
        wall_s: wall-clock time of the run [s].
    """

    mission: str
    arbiter: str
    perception: str
    targets_total: int
    captured: int
    capture_times: np.ndarray
    time_s: float
    distance_m: float
    t: np.ndarray
    pose: np.ndarray
    goal: np.ndarray
    source: np.ndarray
    target_paths: list
    events: list
    failures: dict
    detections: np.ndarray
    frames: np.ndarray
    end: str
    wall_s: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def never_captured(self) -> int:
        return self.targets_total - self.captured

    def row(self) -> dict:
        """One ``runs.csv`` row, the paper's integration-table columns plus the arbiter."""
        return {"group": self.mission, "type": "twin", "perception": self.perception, "arbiter": self.arbiter,
                "bottles": self.targets_total, "captured_autonomous": self.captured,
                "captured_manual": self.never_captured, "time_autonomous_s": round(self.time_s, 1),
                "total_distance_m": round(self.distance_m, 1), **{k: self.failures[k] for k in FAILURE_MODES},
                "end": self.end, **{k: round(v, 4) for k, v in self.extra.items() if k.startswith("replan")}}  # fmt: skip


class Targets:
    """The floating targets: deployment, drift, capture."""

    def __init__(self, mission: Mission):
        self.pos = mission.targets.copy()
        m = len(self.pos)
        self.deployed = np.zeros(m, bool)
        self.captured = np.zeros(m, bool)
        self.capture_t = np.full(m, np.nan)
        self.recovered = np.zeros(m, bool)
        self.paths: list[list] = [[] for _ in range(m)]
        self.next = 0
        self.max_active = mission.max_active or m

    @property
    def active(self) -> np.ndarray:
        return np.flatnonzero(self.deployed & ~self.captured & ~self.recovered)

    def deploy(self, t: float, events: list) -> None:
        while self.next < len(self.pos) and len(self.active) < self.max_active:
            self.deployed[self.next] = True
            events.append({"t": t, "kind": "deploy", "target": self.next})
            self.next += 1

    def drift(self, velocity: np.ndarray, dt: float) -> None:
        a = self.active
        self.pos[a] += velocity * dt

    def drift_with(self, twin: KingfisherTwin, mission: Mission, dt: float) -> None:
        """One control period of drift: the mission's leeway, plus the twin's surface current and
        ``windage`` x its wind force (world x, y) when the twin has weather."""
        leeway = np.asarray(mission.leeway, dtype=float)
        if twin.cfg.weather.enabled:
            self.drift(twin.current + leeway + mission.windage * twin.wind[:2], dt)
        else:
            self.drift(leeway, dt)

    @property
    def done(self) -> bool:
        return self.next >= len(self.pos) and not len(self.active)

    def capture_and_recover(self, t: float, true_pose: np.ndarray, mission: Mission, events: list) -> None:
        """Captures the targets in the net (or within ``capture_radius``), records every floating
        target's position, recovers those beyond ``recovery_margin``, deploys the next ones."""
        act = self.active
        if len(act):
            if mission.capture_radius is None:
                caught = act[in_net(true_pose, self.pos[act])]
            else:
                caught = act[np.hypot(*(self.pos[act] - true_pose[:2]).T) <= mission.capture_radius]
            for i in caught:
                self.captured[i], self.capture_t[i] = True, t
                events.append({"t": t, "kind": "capture", "target": int(i)})
            self.deploy(t, events)
            act = self.active
        x0, y0, x1, y1 = mission.area
        rm = mission.recovery_margin
        for i in act:
            self.paths[i].append(self.pos[i].copy())
            px, py = self.pos[i]
            if rm is not None and not (x0 - rm <= px <= x1 + rm and y0 - rm <= py <= y1 + rm):
                self.recovered[i] = True
                events.append({"t": t, "kind": "recovered", "target": int(i)})
        if self.recovered[act].any():
            self.deploy(t, events)

    def visible(self) -> np.ndarray:
        """Every target by its index; those not floating (not deployed, captured, recovered) NaN."""
        floating = np.zeros(len(self.pos), bool)
        floating[self.active] = True
        return np.where(floating[:, None], self.pos, np.nan)


class _Pursuits:
    """The evaluator's bookkeeping of what the arbiter pursues (ground truth the arbiter never
    sees): goal and waypoint events, and the failure modes of abandoned pursuits.

    A pursuit that ends is judged :data:`PURSUIT_GRACE_S` later: a tracker takes a bottle for
    collected when its estimate enters the net, a moment before the bottle itself does, so a
    pursuit whose target is captured within that time ended in a capture, not a failure."""

    def __init__(self):
        self.pursuit, self.k = -1, 0
        self.closest = math.inf  # the boat's closest approach to the pursued target [m]
        self.fails = dict.fromkeys(FAILURE_MODES, 0)
        self.pending: list[dict] = []  # ended pursuits not judged yet

    def update(self, t: float, choice, tg: Targets, perc, true_pose: np.ndarray, events: list) -> None:
        new = choice.target if choice.source in ("detection", "track") else -1
        if choice.waypoint_index != self.k:
            events.append({"t": t, "kind": "waypoint", "index": int(choice.waypoint_index)})
            self.k = choice.waypoint_index
        if self.pursuit >= 0:
            self.closest = min(self.closest, math.hypot(*(tg.pos[self.pursuit] - true_pose[:2])))
        self.judge(t, tg, events)
        if new == self.pursuit:
            return
        events.append({"t": t, "kind": "goal", "source": choice.source, "target": int(new),
                       "goal": None if choice.goal is None else tuple(map(float, choice.goal))})  # fmt: skip
        old = self.pursuit
        if old >= 0 and not tg.captured[old] and not tg.recovered[old]:
            seen = bool(_in_view(perc.camera, true_pose, tg.pos[old : old + 1], perc.max_range)[0])
            kind = ("goal_switches" if new >= 0 else "left_eligible_region") if seen else "lost_at_fov_edge"
            self.pending.append({"t": t, "kind": "switch", "mode": kind, "target": int(old), "to": int(new),
                                 "closest_m": round(self.closest, 3), "near_miss": self.closest <= NEAR_MISS_M})  # fmt: skip
        self.pursuit, self.closest = new, math.inf

    def judge(self, t: float, tg: Targets, events: list) -> None:
        """Counts the ended pursuits older than the grace time (all of them at ``t = inf``) whose
        target was not captured within it; logs each as a ``"switch"`` event."""
        while self.pending and t - self.pending[0]["t"] >= PURSUIT_GRACE_S:
            e = self.pending.pop(0)
            if tg.captured[e["target"]] and tg.capture_t[e["target"]] <= e["t"] + PURSUIT_GRACE_S:
                continue
            self.fails[e["mode"]] += 1
            self.fails["near_misses"] += int(e["near_miss"])
            events.append(e)


def _make_perception(perception, spec, seed: int):
    """The perception object and its label for :func:`run_mission`'s ``perception`` argument."""
    if perception == "simulated":
        return make_perception(spec, seed), "SP"
    if perception == "rendered":
        from asvrl.integration.rendered import RenderedPerception

        return RenderedPerception(seed=seed), "RP-rendered"
    return perception, getattr(perception, "label", type(perception).__name__)


def mission_twin(mission: Mission, seed: int, twin_config: TwinConfig | None = None):
    """The twin of the mission's condition and weather, at its start pose; and the perception spec."""
    base = twin_config if twin_config is not None else TwinConfig()
    weather = mission.weather if mission.weather is not None else WeatherConfig(enabled=False)
    setup = twin_setup(get_condition(mission.condition), replace(base, weather=weather, seed=seed))
    twin = KingfisherTwin(setup.config)
    twin.reset(pose=mission.start_pose, seed=seed)
    if setup.payload:
        twin.set_payload(**setup.payload, resettle=True)
    return twin, setup.perception


def _in_view(camera: CameraModel, pose, xy: np.ndarray, max_range: float) -> np.ndarray:
    """Which world points the camera sees from ``pose`` (level hull; the evaluator's test)."""
    if not len(xy):
        return np.zeros(0, bool)
    bx, by = world_to_body(xy[:, 0] - pose[0], xy[:, 1] - pose[1], float(pose[2]))
    pts = np.stack([np.asarray(bx), np.asarray(by)], 1)
    _, vis = camera.project_np(pts)
    return vis & (np.hypot(pts[:, 0], pts[:, 1]) <= max_range)


def run_mission(controller: Callable[[np.ndarray], np.ndarray], mission: Mission, arbiter, perception="simulated",
                seed: int = 0, progress: bool = False, twin_config: TwinConfig | None = None) -> MissionResult:  # fmt: skip
    """Runs ``mission`` on the twin with ``controller`` and ``arbiter``.

    Args:
        controller: observation [8] -> command [2] (NumPy), or a torch / TorchScript policy
            (adapted by :func:`asvrl.envs.twin.as_controller`).
        mission: the :class:`Mission`.
        arbiter: a :class:`~asvrl.integration.NearestEligibleArbiter` or
            :class:`~asvrl.integration.TrackingArbiter` (anything with ``reset(waypoints)`` and
            ``update(t, pose, detections) -> GoalChoice``).
        perception: ``"simulated"`` (the paper's SP through :class:`SimulatedPerception` with the
            condition's noise), ``"rendered"`` (a :class:`~asvrl.integration.RenderedPerception`
            with the default blob detector), or a perception object with ``reset(t)``,
            ``update(t, true_eta, targets, measured) -> detections`` and ``camera``, ``max_range``.
        seed: weather, sensors and perception noise.
        progress: a tqdm bar over mission time.
        twin_config: the twin's base configuration (default: Kingfisher defaults).
    """
    import time

    from tqdm.auto import tqdm

    t_wall = time.perf_counter()
    if callable(getattr(controller, "reset", None)):  # the controller protocol: a stateful one starts fresh
        controller.reset(0)
    twin, spec = mission_twin(mission, seed, twin_config)
    perc, label = _make_perception(perception, spec, seed)
    perc.reset(0.0)
    arbiter.reset(mission.waypoints, mission.area, laps=mission.laps)
    tg = Targets(mission)
    events: list[dict] = []
    tg.deploy(0.0, events)
    book = _Pursuits()
    dt = twin.cfg.control_dt
    sources, det_log, frame_log = [], [], []
    dist, last_xy = [0.0], twin.state.eta[:2].copy()
    bar = tqdm(total=round(mission.time_limit_s), unit="s", desc=mission.name, disable=not progress, leave=False)

    def true_pose() -> np.ndarray:
        e = twin.state.eta
        return np.array([e[0], e[1], e[5]])

    def capture(k: int, t: float) -> str | None:
        tg.capture_and_recover(t, true_pose(), mission, events)
        return "no_targets_left" if tg.done and mission.stop_when_all_captured else None

    def arbitrate(t: float, m: dict):
        pose = true_pose()
        if hasattr(perc, "observe"):
            perc.observe(t, m)
        dets = perc.update(t, twin.state.eta, tg.visible(), m["pose"])
        for d in dets:
            j = d.target
            rng = math.hypot(*(tg.pos[j] - pose[:2])) if j >= 0 else math.nan
            err = math.hypot(d.world[0] - tg.pos[j][0], d.world[1] - tg.pos[j][1]) if j >= 0 else math.nan
            det_log.append((d.stamp, j, rng, err, d.world[0], d.world[1]))
        frame_log.extend(getattr(perc, "frame_log", lambda: [])())
        choice = arbiter.update(t, m["pose"], dets)
        book.update(t, choice, tg, perc, pose, events)
        if choice.goal is not None:
            sources.append(choice.source)
        return choice.goal

    def drift_and_distance(k: int, cmd) -> None:
        tg.drift_with(twin, mission, dt)
        xy = twin.state.eta[:2]
        dist[0] += float(math.hypot(*(xy - last_xy)))
        last_xy[:] = xy
        if k % 10 == 0:
            bar.update(int(twin.state.t) - bar.n)

    rec = run_episode(twin, as_controller(controller), arbitrate, int(round(mission.time_limit_s / dt)),
                      before=capture, after=drift_and_distance)  # fmt: skip
    bar.close()
    book.judge(math.inf, tg, events)
    logs = (sources, det_log, frame_log, dist[0], time.perf_counter() - t_wall)
    return _mission_result(mission, arbiter, label, twin, tg, book, rec, events, logs)


def _planner_stats(arbiter) -> dict:
    """Re-plans and their mean / largest wall time [ms] of an arbiter that plans (``plan_times``)."""
    times = getattr(arbiter, "plan_times", None)
    if times is None:
        return {}
    ms = np.asarray(times, dtype=float) * 1e3
    return {"replans": len(ms), "replan_ms_mean": float(ms.mean()) if len(ms) else 0.0,
            "replan_ms_max": float(ms.max()) if len(ms) else 0.0}  # fmt: skip


def _mission_result(mission: Mission, arbiter, label: str, twin, tg: Targets, book: _Pursuits, rec, events: list,
                    logs: tuple) -> MissionResult:  # fmt: skip
    sources, det_log, frame_log, distance, wall_s = logs
    end = {"no_goal": "tour_done"}.get(rec.end, rec.end)
    captured = int(tg.captured.sum())
    fails = book.fails
    fails["never_captured"] = len(tg.pos) - captured
    fails["left_area"] = int(tg.recovered.sum())
    eta = rec.array("eta").reshape(-1, 6)
    return MissionResult(
        mission.name, getattr(arbiter, "name", type(arbiter).__name__), label, len(tg.pos), captured, tg.capture_t,
        float(twin.state.t), distance, rec.array("t"), np.ascontiguousarray(eta[:, [0, 1, 5]]),
        np.asarray(rec.samples["goal"]).reshape(-1, 2), np.asarray(sources), [np.asarray(p).reshape(-1, 2) for p in tg.paths],
        events, fails, np.asarray(det_log, dtype=float).reshape(-1, 6), np.asarray(frame_log, dtype=float).reshape(-1, 4),
        end, wall_s, extra={"nonfinite_commands": rec.nonfinite_commands, **_planner_stats(arbiter)},
    )  # fmt: skip
