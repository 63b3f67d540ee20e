"""The obstacle slots of the stage-1 env (:class:`asvrl.envs.ASVEnv` inherits them): per-env discs
and wall segments, drawn or given at reset, the hull's clearance, range beams, and the collision
that ends an episode. Batched over envs x obstacles (:mod:`asvrl.geometry.rays`)."""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDictBase

from asvrl.envs.capture import REWARD_TERMS
from asvrl.geometry.rays import hull_clearance, ray_cast
from asvrl.spec.obstacles import FAR
from asvrl.spec.vessel import HULL_FOOTPRINT

__all__ = ["ObstacleSlots", "OBSTACLE_TERMS"]

#: reset entries ``("obstacles", k)`` of an env with obstacle slots: discs [N, K, 3], segments [N, M, 4]
_OBSTACLE_KEYS: dict[str, int] = {"discs": 3, "segments": 4}
#: the reward terms an env with obstacle slots adds (weights ``RewardWeights.collision`` and ``.proximity``)
OBSTACLE_TERMS: tuple[str, ...] = ("collision", "proximity")


class ObstacleSlots:
    """Mixin of :class:`~asvrl.envs.ASVEnv`: its obstacle slots (see the env's docstring)."""

    def _init_obstacles(self, slots, compile_step: bool) -> None:
        n, dev = self.num_envs, self.device
        self.obstacle_slots = self._slots(slots)
        k_slots, m_slots = self.obstacle_slots
        self._discs = torch.zeros(n, k_slots, 3, device=dev)
        self._discs[..., :2] = FAR
        self._segments = torch.full((n, m_slots, 4), FAR, device=dev)
        # compiled with the step: fused, the 32-beam cast at N = 4096 runs ~7x faster on this CPU
        on = compile_step and self.has_obstacles
        self._cast = torch.compile(ray_cast, dynamic=False) if on else ray_cast
        self._clear = torch.compile(hull_clearance, dynamic=False) if on else hull_clearance

    @property
    def reward_term_names(self) -> tuple[str, ...]:
        """The terms under ``reward_terms``: the paper's seven, and :data:`OBSTACLE_TERMS` with obstacles."""
        return REWARD_TERMS + OBSTACLE_TERMS if self.has_obstacles else REWARD_TERMS

    def _slots(self, slots) -> tuple[int, int]:
        sampler = self.task.obstacles
        if slots is None:
            return (sampler.max_discs, sampler.max_segments) if sampler is not None else (0, 0)
        if (isinstance(slots, (str, bytes)) or len(slots) != 2
                or not all(isinstance(x, int) and not isinstance(x, bool) and x >= 0 for x in slots)):  # fmt: skip
            raise ValueError(f"obstacle_slots must be two integers >= 0 (discs, segments), got {slots!r}")
        if sampler is not None and (slots[0] < sampler.max_discs or slots[1] < sampler.max_segments):
            raise ValueError(f"obstacle_slots {tuple(slots)} hold fewer than task.obstacles draws "
                             f"({sampler.max_discs}, {sampler.max_segments})")  # fmt: skip
        return int(slots[0]), int(slots[1])

    @property
    def has_obstacles(self) -> bool:
        """Whether this env holds obstacle slots (and so its collision keys and terms)."""
        return sum(self.obstacle_slots) > 0

    def obstacles(self) -> tuple[torch.Tensor, torch.Tensor]:
        """Copies of the current layouts: discs ``[N, K, 3]`` and segments ``[N, M, 4]`` (world)."""
        return self._discs.clone(), self._segments.clone()

    def ranges(self, angles: torch.Tensor, max_range: float, rows: torch.Tensor | None = None) -> torch.Tensor:
        """True ranges ``[N, B]`` [m] of beams at body angles ``angles [B]`` from the true pose to
        the nearest obstacle, ``max_range`` where none is within it (``rows``: only those envs, ``[R, B]``)."""
        if rows is None:
            return self._cast(self._eta, angles.to(self.device), self._discs, self._segments, float(max_range))
        return ray_cast(self._eta[rows], angles.to(self.device), self._discs[rows], self._segments[rows], float(max_range))

    def clearance(self) -> torch.Tensor:
        """The hull's distance ``[N]`` [m] to the nearest obstacle (<= 0: touching; inf: none)."""
        return self._clear(self._eta, self._discs, self._segments, *HULL_FOOTPRINT)

    # ------------------------------------------------------------------ specs and params

    def _reset_obstacles(self, given: TensorDictBase, mask: torch.Tensor) -> None:
        """The layouts of the rows being reset: given as reset entries, else drawn from
        ``task.obstacles`` around each start and goal (a NumPy generator seeded from the env's own),
        else open water; a start whose hull touches an obstacle is refused."""
        (k_slots, m_slots), dev = self.obstacle_slots, self.device
        rows = mask.nonzero().flatten()  # only these are drawn and checked (partial resets come nearly every step)
        r = len(rows)
        if r == 0:
            return
        sampler = self.task.obstacles
        discs = torch.zeros(r, k_slots, 3, device=dev)
        discs[..., :2] = FAR
        segs = torch.full((r, m_slots, 4), FAR, device=dev)
        if sampler is not None:
            seed = int(torch.randint(0, 2**62, (), generator=self.rng, device=dev))
            start = self._start[rows].cpu().double().numpy()
            d_np, s_np = sampler.sample(np.random.default_rng(seed), self._goal[rows].cpu().double().numpy() - start)
            d_np[..., :2] += np.where(d_np[..., 2:3] > 0, start[:, None, :], 0.0)
            s_np += np.where(s_np[..., :1] < FAR / 2, np.tile(start, 2)[:, None, :], 0.0)
            discs[:, : d_np.shape[1]] = torch.as_tensor(d_np, dtype=torch.float32, device=dev)
            segs[:, : s_np.shape[1]] = torch.as_tensor(s_np, dtype=torch.float32, device=dev)
        for key, width in _OBSTACLE_KEYS.items():
            val = given.get(("obstacles", key), None)
            if val is None:
                continue
            val = self._check_entry(("obstacles", key), val, (k_slots if key == "discs" else m_slots, width), mask)[rows]
            if key == "discs":
                if bool((val[..., 2] < 0).any()):
                    raise ValueError("reset entry ('obstacles', 'discs') has a negative radius")
                discs = val
            else:
                segs = val
        clear = hull_clearance(self._eta[rows], discs, segs, *HULL_FOOTPRINT)
        if bool((clear <= 0).any()):
            bad = rows[clear <= 0]
            raise ValueError(f"the start of env(s) {bad[:8].tolist()} is inside an obstacle (the hull touches it at reset)")
        self._discs = self._discs.index_copy(0, rows, discs)
        self._segments = self._segments.index_copy(0, rows, segs)


    def _obstacle_step(self, success, terms: dict, out: dict, reward, terminated, truncated):
        """The collision check after a step: its terms, reward and termination (``[N]`` tensors)."""
        w = self.task.rewards
        clear = self.clearance()
        hit = clear <= 0
        near = (1.0 - clear / w.proximity_margin).clamp_min(0.0)
        # a collision ends the episode and is never a success (the bonus that step is taken back)
        reward = reward + w.collision * hit + w.proximity * near - w.success * (hit & (success > 0))
        terms["success"] = torch.where(hit, 0.0, success).unsqueeze(-1)
        terms.update(collision=hit.float().unsqueeze(-1), proximity=near.unsqueeze(-1))
        out.update(clearance=clear.unsqueeze(-1), collision=hit.unsqueeze(-1))
        return reward, terminated | hit, truncated & ~hit
