"""A re-planned collection tour over the tracker's confirmed tracks: :class:`TourArbiter`.

The greedy :class:`~asvrl.integration.TrackingArbiter` pursues the cheapest next track. The tour
arbiter instead orders *every* confirmed track into one open path from the boat to the point
where the coverage tour resumes (its next waypoint), minimising the path's travel: the sum of
the legs' lengths plus ``turn_radius`` x the heading change the first leg needs (the greedy
arbiter's cost-to-go, extended over the whole path; divided by the transit speed this is the
time to collect them all and get back to the search). Each track enters the path at its
predicted intercept under its estimated drift (as the greedy arbiter aims).

:func:`plan_tour` solves that open path: exactly by dynamic programming over subsets
(Held-Karp, vectorised over each subset size) for up to ``exact_max`` targets, and above that by
cheapest insertion improved with 2-opt and single-node or-opt moves until no move improves or
the time budget is spent. The arbiter re-plans at events (a track confirmed, collected or lost;
the tour's next waypoint changed) and every ``replan_period`` seconds (drift), and keeps its
current first target unless the new plan is shorter by ``switch_margin`` (hysteresis: near-ties
do not make the goal oscillate).
"""

from __future__ import annotations

import functools
import math
import time

import numpy as np

from asvrl.integration.arbiter import GoalChoice
from asvrl.integration.tracking import TargetTracker
from asvrl.integration.tracking_arbiter import TrackingArbiter
from asvrl.perception.detection import Detection

__all__ = ["TourArbiter", "TourCosts", "plan_tour", "tour_costs", "tour_cost", "held_karp", "improve_tour"]


class TourCosts:
    """The open path's costs over ``points`` [n, 2], from the boat at ``start`` (x, y) heading
    ``heading`` to ``end`` (or open): a leg costs its length, a node the heading change there
    times ``turn_radius`` (a turn of angle a costs about a turning radius times a; the boat's
    own heading counts at the first leg, the last leg's heading at the end).

    Node indices: the points 0..n-1, the start n, the end n + 1, and two pads (n + 2 before the
    start, n + 3 after the end) so that every node of a path has neighbours. ``a`` [n + 4, n + 4]
    holds the legs; :meth:`turn` the node costs (``turn(i, j, k)`` at j on i -> j -> k, computed
    on demand from the legs' headings; symmetric in i and k, so reversing a stretch leaves its
    inner turns unchanged).
    """

    def __init__(self, start, heading: float, points, end=None, turn_radius: float = 1.5):
        q = np.asarray(points, dtype=float).reshape(-1, 2)
        n = self.n = len(q)
        s = np.asarray(start, dtype=float)[:2]
        e = s if end is None else np.asarray(end, dtype=float)[:2]
        pos = np.concatenate([q, s[None], e[None]])
        a = np.full((n + 4, n + 4), np.inf)
        d = pos[None] - pos[:, None]  # d[i, j]: from i to j
        a[: n + 2, : n + 2] = np.hypot(d[..., 0], d[..., 1])
        a[n, n + 1] = 0.0  # the empty path
        a[n + 2, n] = a[n + 1, n + 3] = 0.0
        if end is None:
            a[:n, n + 1] = 0.0
        ang = np.zeros((n + 4, n + 4))
        ang[: n + 2, : n + 2] = np.arctan2(d[..., 1], d[..., 0])  # heading of the leg i -> j
        ang[n + 2, n] = heading  # the boat's own heading "arrives" at the start
        self.a, self.turn_radius, self.open = a, float(turn_radius), end is None
        self._cos, self._sin = np.cos(ang), np.sin(ang)
        self._table = None
        if n <= 24:  # small: tabulate every triple once ((n + 4)^3 <= 21952 entries)
            r = np.arange(n + 4)
            self._table = self.turn(r[:, None, None], r[None, :, None], r[None, None, :])

    def turn(self, i, j, k) -> np.ndarray:
        """The cost of the heading change at j on i -> j -> k (index arrays broadcast)."""
        if self._table is not None:
            return self._table[i, j, k]
        i, j, k = np.asarray(i), np.asarray(j), np.asarray(k)
        n = self.n
        c1, s1, c2, s2 = self._cos[i, j], self._sin[i, j], self._cos[j, k], self._sin[j, k]
        cost = self.turn_radius * np.abs(np.arctan2(c1 * s2 - s1 * c2, c1 * c2 + s1 * s2))
        none = (k == n + 3) | ((k == n + 1) & self.open)  # nothing after the end; no turn towards an open end
        return np.where(none, 0.0, cost)

    def path(self, order) -> np.ndarray:
        """The padded path of an order of the points."""
        n = self.n
        return np.asarray([n + 2, n, *[int(i) for i in order], n + 1, n + 3], dtype=np.int64)

    def cost(self, order) -> float:
        """The cost of visiting the points in ``order``."""
        return self.path_cost(self.path(order))

    def path_cost(self, p: np.ndarray) -> float:
        return float(self.a[p[:-1], p[1:]].sum() + self.turn(p[:-2], p[1:-1], p[2:]).sum())


def tour_costs(start, heading: float, points, end=None, turn_radius: float = 1.5) -> TourCosts:
    """:class:`TourCosts` of a planning problem."""
    return TourCosts(start, heading, points, end, turn_radius)


def tour_cost(order, costs: TourCosts) -> float:
    """The cost of visiting the points in ``order``."""
    return costs.cost(order)


@functools.lru_cache(maxsize=16)
def _layers(n: int) -> tuple[np.ndarray, ...]:
    """The subsets of n elements as bit masks, grouped by size."""
    masks = np.arange(1 << n)
    size = np.zeros(1 << n, dtype=np.int64)
    for k in range(n):
        size += (masks >> k) & 1
    return tuple(masks[size == s] for s in range(n + 1))


def held_karp(costs: TourCosts) -> tuple[np.ndarray, float]:
    """The optimal order by dynamic programming over (subset, previous point, last point):
    exact with the turning costs, O(2^n n^3) (n <= ~10)."""
    n = costs.n
    if n == 0:
        return np.zeros(0, np.int64), 0.0
    a = costs.a
    prev = np.arange(n + 1)  # previous-point indices (the start is n)
    turn = costs.turn(prev[:, None, None], np.arange(n)[None, :, None], np.arange(n + 2)[None, None, :])  # [prev, last, next]
    full = (1 << n) - 1
    dp = np.full((1 << n, n + 1, n), np.inf)  # [subset, previous (n: the start), last]
    parent = np.full((1 << n, n + 1, n), -1, dtype=np.int64)
    idx = np.arange(n)
    dp[1 << idx, n, idx] = a[n, :n] + costs.turn(n + 2, n, idx)
    for masks in _layers(n)[1:n]:
        d = dp[masks]  # [m, n + 1, n]
        for k in range(n):
            sel = ((masks >> k) & 1) == 0
            if not sel.any():
                continue
            via = d[sel] + turn[:, :, k][None]  # [m, prev, last]: the turn at last towards k
            best = via.argmin(1)  # [m, last]
            val = np.take_along_axis(via, best[:, None], 1)[:, 0] + a[:n, k][None]
            new = masks[sel] | (1 << k)
            dp[new, :n, k] = val
            parent[new, :n, k] = best
    fin = dp[full] + turn[:, :, n + 1] + a[:n, n + 1][None]  # [prev, last]
    j, last = np.unravel_index(int(np.argmin(fin)), fin.shape)
    total = float(fin[j, last])
    order, mask, j, last = [int(last)], full, int(j), int(last)
    while j != n:
        pj = int(parent[mask, j, last])
        mask ^= 1 << last
        order.append(j)
        j, last = pj, j
    return np.asarray(order[::-1], dtype=np.int64), total


def _insertion(costs: TourCosts, p: np.ndarray, todo: list[int]) -> np.ndarray:
    """Cheapest insertion (turns included) of the points ``todo`` into the padded path ``p``."""
    todo = list(todo)
    while todo:
        delta, e = _insertion_deltas(costs, p, todo)
        ei, xi = np.unravel_index(int(np.argmin(delta)), delta.shape)
        p = np.insert(p, int(e[ei]) + 1, todo.pop(int(xi)))
    return p


def _insertion_deltas(costs: TourCosts, p: np.ndarray, todo: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """The change of cost when point ``todo[x]`` goes between ``p[e]`` and ``p[e + 1]``, for every
    (e, x) (turns included: the one at the inserted point and the two either side), and the ``e``."""
    a, turn = costs.a, costs.turn
    x = np.asarray(todo)[None]
    e = np.arange(1, len(p) - 2)[:, None]  # insert between p[e] and p[e + 1]
    pe0, pe, pe1, pe2 = p[e - 1], p[e], p[e + 1], p[e + 2]
    delta = (a[pe, x] + a[x, pe1] - a[pe, pe1] + turn(pe0, pe, x) - turn(pe0, pe, pe1) + turn(pe, x, pe1)
             + turn(x, pe1, pe2) - turn(pe, pe1, pe2))  # fmt: skip
    return delta, e[:, 0]


def _two_opt_deltas(costs: TourCosts, p: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """The change of cost when p[i..j] is reversed, for every pair (turns included)."""
    a, t = costs.a, costs.turn
    return (a[p[i - 1], p[j]] + a[p[i], p[j + 1]] - a[p[i - 1], p[i]] - a[p[j], p[j + 1]]
            + t(p[i - 2], p[i - 1], p[j]) + t(p[i - 1], p[j], p[j - 1]) + t(p[i + 1], p[i], p[j + 1])
            + t(p[i], p[j + 1], p[j + 2]) - t(p[i - 2], p[i - 1], p[i]) - t(p[i - 1], p[i], p[i + 1])
            - t(p[j - 1], p[j], p[j + 1]) - t(p[j], p[j + 1], p[j + 2]))  # fmt: skip


def _relocation_deltas(costs: TourCosts, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The change of cost when the point at position k moves to edge e (between p[e] and
    p[e + 1]), for every k and every edge not touching k's neighbourhood (those moves are
    2-opt moves): ``(delta [k, e], k, e)``."""
    a, t = costs.a, costs.turn
    k = np.arange(2, len(p) - 2)[:, None]
    e = np.arange(1, len(p) - 2)[None]
    x = p[k]
    removal = (a[p[k - 1], p[k + 1]] - a[p[k - 1], x] - a[x, p[k + 1]] + t(p[k - 2], p[k - 1], p[k + 1])
               - t(p[k - 2], p[k - 1], x) + t(p[k - 1], p[k + 1], p[k + 2]) - t(x, p[k + 1], p[k + 2])
               - t(p[k - 1], x, p[k + 1]))  # fmt: skip
    insert = (a[p[e], x] + a[x, p[e + 1]] - a[p[e], p[e + 1]] + t(p[e - 1], p[e], x) - t(p[e - 1], p[e], p[e + 1])
              + t(p[e], x, p[e + 1]) + t(x, p[e + 1], p[e + 2]) - t(p[e], p[e + 1], p[e + 2]))  # fmt: skip
    near = (e >= k - 3) & (e <= k + 2)
    return np.where(near, np.inf, removal + insert), k[:, 0], e[0]


def improve_tour(costs: TourCosts, p: np.ndarray, deadline: float = math.inf, max_moves: int | None = None) -> np.ndarray:
    """2-opt and relocation (one point moved to another edge) on the padded path ``p``, the
    best move first, until no move improves, ``max_moves`` moves were made (default 3 per
    point) or ``deadline`` (``time.perf_counter``) passes."""
    m = len(p) - 4
    if m < 2:
        return p
    i2, j2 = np.triu_indices(m, 1)
    i2, j2 = i2 + 2, j2 + 2  # reverse p[i..j], 2 <= i < j <= m + 1
    for _ in range(3 * m if max_moves is None else max_moves):
        if time.perf_counter() >= deadline:
            break
        two = _two_opt_deltas(costs, p, i2, j2)
        best = int(np.argmin(two))
        if two[best] < -1e-9:
            i, j = i2[best], j2[best]
            p = p.copy()
            p[i : j + 1] = p[i : j + 1][::-1]
            continue
        rel, ks, es = _relocation_deltas(costs, p)
        ki, ei = np.unravel_index(int(np.argmin(rel)), rel.shape)
        if not rel[ki, ei] < -1e-9:
            break
        k, e = int(ks[ki]), int(es[ei])
        q = np.delete(p, k)
        p = np.insert(q, e + 1 if e < k else e, p[k])
    return p


def plan_tour(costs: TourCosts, exact_max: int = 8, time_budget_s: float | None = None,
              initial=None) -> tuple[np.ndarray, float]:  # fmt: skip
    """The order of every point that minimises :class:`TourCosts`: exact for ``n <= exact_max``
    (:func:`held_karp`), else cheapest insertion (into ``initial``, a partial order, when given)
    improved by :func:`improve_tour` to a local optimum, or until ``time_budget_s`` is spent
    (then the result depends on the machine's speed). Returns ``(order, cost)``."""
    n = costs.n
    if n <= exact_max:
        return held_karp(costs)
    deadline = math.inf if time_budget_s is None else time.perf_counter() + time_budget_s
    init = [int(i) for i in (initial if initial is not None else [])]
    p = _insertion(costs, costs.path(init), [i for i in range(n) if i not in set(init)])
    p = improve_tour(costs, p, deadline)
    order = p[2:-2]
    return order, costs.cost(order)


class TourArbiter(TrackingArbiter):
    """Collection order by a re-planned tour over the confirmed tracks (see the module).

    Everything else is the :class:`~asvrl.integration.TrackingArbiter`'s: the tracker, memory,
    coverage, area margin, intercept. Args beyond its own:

        switch_margin: a new plan that changes the current first target is taken only when it is
            this much shorter [m]. replan_period: re-plan at least this often [s] (the targets
            drift). exact_max: the largest set solved exactly. time_budget_s: a bound on the
            heuristic per re-plan [s] (``None``: to its local optimum, the same on any machine).
        end_at_waypoint: the path ends at the tour's next waypoint (``False``: open).

    ``plan_times`` holds each re-plan's wall time [s].
    """

    name = "tour"

    def __init__(self, tracker: TargetTracker | None = None, switch_margin: float = 1.0, replan_period: float = 2.0,
                 exact_max: int = 8, time_budget_s: float | None = None, end_at_waypoint: bool = True,
                 **kwargs):  # fmt: skip
        for key, val in (("switch_margin", switch_margin), ("replan_period", replan_period),
                         ("time_budget_s", 0.0 if time_budget_s is None else time_budget_s)):  # fmt: skip
            if not (math.isfinite(val) and val >= 0):
                raise ValueError(f"TourArbiter: {key} must be finite and >= 0, got {val}")
        if not 0 <= int(exact_max) <= 12:
            raise ValueError(f"TourArbiter: exact_max must be in 0..12 (2^n n^2 work), got {exact_max}")
        self.switch_margin, self.replan_period = float(switch_margin), float(replan_period)
        self.exact_max, self.time_budget_s = int(exact_max), time_budget_s
        self.end_at_waypoint = bool(end_at_waypoint)
        super().__init__(tracker, **kwargs)

    def params(self) -> dict[str, float]:
        return {**super().params(), "switch_margin": self.switch_margin, "replan_period": self.replan_period,
                "exact_max": self.exact_max, "time_budget_s": self.time_budget_s}  # fmt: skip

    def reset(self, waypoints, area=None, laps: int = 1) -> None:
        super().reset(waypoints, area, laps)
        self.plan: list[int] = []  # track ids in collection order
        self._plan_k, self._t_plan = -1, -math.inf
        self.plan_times: list[float] = []

    def update(self, t: float, pose, detections: list[Detection] = ()) -> GoalChoice:
        p = self._observe(t, pose, detections)
        c = self._candidates(t)
        if not len(c["id"]):
            self.plan = []
            return self._waypoint_or_done()
        ids = [int(i) for i in c["id"]]
        if set(ids) != set(self.plan) or self.k != self._plan_k or t - self._t_plan >= self.replan_period:
            self._replan(ids, self._intercepts(c["position"], c["velocity"], c["velocity_cov"], p), p, t)
        return self._pursue(c, ids.index(self.plan[0]), t, p)

    def _replan(self, ids: list[int], q: np.ndarray, p: np.ndarray, t: float) -> None:
        t0 = time.perf_counter()
        end = None if self.tour_done or not self.end_at_waypoint else self.waypoints[self.k]
        costs = TourCosts(p[:2], p[2], q, end, self.turn_radius)
        where = {tid: i for i, tid in enumerate(ids)}
        kept = [where[tid] for tid in self.plan if tid in where]
        # the current plan, the new tracks inserted where cheapest; the heuristic starts from it
        current = _insertion(costs, costs.path(kept), [i for i in range(len(ids)) if i not in set(kept)])[2:-2]
        order, cost = plan_tour(costs, self.exact_max, self.time_budget_s, initial=current)
        if kept and int(order[0]) != kept[0]:
            # the best plan that keeps the current first target: a new first one must beat it by the margin
            first = kept[0]
            rest = np.asarray([i for i in range(len(ids)) if i != first], dtype=np.int64)
            sub = TourCosts(q[first], math.atan2(*(q[first] - p[:2])[::-1]), q[rest], end, self.turn_radius)
            sub_order, sub_cost = plan_tour(sub, self.exact_max, self.time_budget_s,
                                            initial=[int(np.flatnonzero(rest == i)[0]) for i in current if i != first])  # fmt: skip
            keep_cost = costs.a[costs.n, first] + float(costs.turn(costs.n + 2, costs.n, first)) + sub_cost
            if cost > keep_cost - self.switch_margin:
                order = np.concatenate([[first], rest[sub_order]]).astype(np.int64)
        self.plan = [ids[int(i)] for i in order]
        self._plan_k, self._t_plan = self.k, t
        self.plan_times.append(time.perf_counter() - t0)
