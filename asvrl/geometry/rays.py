"""Batched closed-form geometry of obstacles (torch): range beams against discs and line segments,
and the clearance of a rectangular hull footprint.

Shapes: ``N`` envs, ``B`` beams, ``K`` discs ``(x, y, radius)``, ``M`` segments ``(x0, y0, x1,
y1)``, all world frame. Padded slots (:data:`asvrl.spec.obstacles.FAR`, zero size) are met by no
beam and touch no hull, so a batch of layouts with different counts is one tensor. No Python loop
over envs, beams or obstacles; the beams use batched matrix products for their dot products.
"""

from __future__ import annotations

import torch

__all__ = ["ray_cast", "ray_cast_discs", "ray_cast_segments", "hull_clearance", "beam_angles"]


def beam_angles(n: int, fov: float, device=None) -> torch.Tensor:
    """``n`` beam angles [rad] in the body frame, evenly over ``fov`` centred on the bow (a full
    circle, ``fov = 2 pi``, has no beam twice at +-pi)."""
    import math

    if n < 1 or not (0 < fov <= 2 * math.pi + 1e-9):
        raise ValueError(f"beam_angles: need n >= 1 and 0 < fov <= 2 pi, got n={n}, fov={fov}")
    if n == 1:
        return torch.zeros(1, device=device)
    if fov >= 2 * math.pi - 1e-9:
        return torch.arange(n, device=device, dtype=torch.float32) * (2 * math.pi / n) - math.pi
    return torch.linspace(-fov / 2, fov / 2, n, device=device)


def ray_cast_discs(origin: torch.Tensor, dirs: torch.Tensor, discs: torch.Tensor) -> torch.Tensor:
    """Distance along each unit ray ``dirs [N, B, 2]`` from ``origin [N, 2]`` to the first disc
    it meets, ``[N, B]`` (``inf`` if none; 0 from inside a disc)."""
    rel = discs[..., :2] - origin[:, None, :]  # [N, K, 2]
    excess = (rel * rel).sum(-1, keepdim=True) - (discs[..., 2:3] * discs[..., 2:3])  # |c - o|^2 - r^2 [N, K, 1]
    # [N, K, B] (discs before beams): the min over discs then reduces a leading axis, ~7x faster than the last
    proj = torch.bmm(rel, dirs.transpose(1, 2))  # along-beam distance of each centre
    h = torch.addcmul(-excess, proj, proj)  # r^2 - perp^2: >= 0 where the beam's line meets the disc
    # from outside a disc a hit has proj > 0 and is t = proj - sqrt(h) >= 0; a miss (h < 0) or a
    # disc behind (proj < 0) reads inf
    miss = (h < 0).logical_or_(proj < 0)
    t = proj.sub_(h.clamp_min_(0.0).sqrt_()).masked_fill_(miss, torch.inf)
    t = t.amin(1)
    inside = (excess[..., 0] < 0).any(-1, keepdim=True)  # a padded slot is far away with zero radius: never inside
    return torch.where(inside, 0.0, t)


def ray_cast_segments(origin: torch.Tensor, dirs: torch.Tensor, segments: torch.Tensor) -> torch.Tensor:
    """Distance along each unit ray ``dirs [N, B, 2]`` from ``origin [N, 2]`` to the first
    segment it crosses, ``[N, B]`` (``inf`` if none; a ray along a segment meets none)."""
    a = segments[..., :2] - origin[:, None, :]  # [N, M, 2]
    e = segments[..., 2:] - segments[..., :2]
    # origin + t d = a + s e:  t = (a x e) / (d x e),  s = (a x d) / (d x e)
    e_perp = torch.stack((e[..., 1], -e[..., 0]), -1)  # d x e = d . (e_y, -e_x)
    denom = torch.bmm(dirs, e_perp.transpose(1, 2))  # [N, B, M]
    a_perp = torch.stack((-a[..., 1], a[..., 0]), -1)  # a x d = d . (-a_y, a_x)
    a_x_d = torch.bmm(dirs, a_perp.transpose(1, 2))
    a_x_e = (a[..., 0] * e[..., 1] - a[..., 1] * e[..., 0])[:, None, :]
    t = a_x_e / denom
    s = a_x_d / denom
    hit = (denom != 0) & (t >= 0) & (s >= 0) & (s <= 1)
    return torch.where(hit, t, torch.inf).amin(-1)


def ray_cast(pose: torch.Tensor, angles: torch.Tensor, discs: torch.Tensor, segments: torch.Tensor,
             max_range: float) -> torch.Tensor:  # fmt: skip
    """Ranges ``[N, B]`` of beams at body angles ``angles [B]`` from ``pose [N, 3]`` to the
    nearest disc or segment, capped at ``max_range`` (nothing within range reads ``max_range``)."""
    world = pose[:, 2:3] + angles[None, :]
    dirs = torch.stack((torch.cos(world), torch.sin(world)), -1)
    origin = pose[:, :2].contiguous()
    out = torch.full(world.shape, float(max_range), dtype=pose.dtype, device=pose.device)
    if discs.shape[1]:
        out = torch.minimum(out, ray_cast_discs(origin, dirs, discs))
    if segments.shape[1]:
        out = torch.minimum(out, ray_cast_segments(origin, dirs, segments))
    return out


def _box_point(qx: torch.Tensor, qy: torch.Tensor, hl: float, hb: float) -> torch.Tensor:
    """Distance from body-frame points to the box |x| <= hl, |y| <= hb (0 inside)."""
    return torch.hypot((qx.abs() - hl).clamp_min(0.0), (qy.abs() - hb).clamp_min(0.0))


def _point_segment(px, py, ax, ay, ex, ey) -> torch.Tensor:
    t = (((px - ax) * ex + (py - ay) * ey) / (ex * ex + ey * ey).clamp_min(1e-12)).clamp(0.0, 1.0)
    return torch.hypot(px - (ax + t * ex), py - (ay + t * ey))


def hull_clearance(pose: torch.Tensor, discs: torch.Tensor, segments: torch.Tensor, length: float,
                   beam: float) -> torch.Tensor:  # fmt: skip
    """The distance ``[N]`` from the hull footprint (a ``length x beam`` rectangle centred on the
    body origin, along the heading) to the nearest obstacle: <= 0 is a collision (a disc's centre
    inside the box reads minus its radius). ``inf`` with no obstacle slots."""
    hl, hb = length / 2, beam / 2
    c, s = torch.cos(pose[:, 2:3]), torch.sin(pose[:, 2:3])
    x, y = pose[:, 0:1], pose[:, 1:2]

    def body(px, py):  # world -> body frame
        dx, dy = px - x, py - y
        return c * dx + s * dy, -s * dx + c * dy

    best = torch.full((pose.shape[0],), torch.inf, dtype=pose.dtype, device=pose.device)
    if discs.shape[1]:
        qx, qy = body(discs[..., 0], discs[..., 1])
        d = _box_point(qx, qy, hl, hb) - discs[..., 2]
        d = torch.where(discs[..., 2] > 0, d, torch.inf)
        best = torch.minimum(best, d.amin(-1))
    if segments.shape[1]:
        ax, ay = body(segments[..., 0], segments[..., 1])
        bx, by = body(segments[..., 2], segments[..., 3])
        ex, ey = bx - ax, by - ay
        # apart: the nearer of each end point to the box and each corner to the segment
        d = torch.minimum(_box_point(ax, ay, hl, hb), _box_point(bx, by, hl, hb))
        for cx, cy in ((hl, hb), (hl, -hb), (-hl, hb), (-hl, -hb)):
            d = torch.minimum(d, _point_segment(cx, cy, ax, ay, ex, ey))
        # crossing: the separating-axis test on x, y and the segment's normal
        ox = (torch.minimum(ax, bx) <= hl) & (torch.maximum(ax, bx) >= -hl)
        oy = (torch.minimum(ay, by) <= hb) & (torch.maximum(ay, by) >= -hb)
        n_len = torch.hypot(ex, ey).clamp_min(1e-12)
        offset = (ax * ey - ay * ex).abs() / n_len  # the box centre's distance to the segment's line
        reach = (hl * ey.abs() + hb * ex.abs()) / n_len  # the box's half-extent along the normal
        cross = ox & oy & (offset <= reach)
        d = torch.where(cross, torch.zeros_like(d), d)
        d = torch.where(n_len > 1e-9, d, torch.inf)
        best = torch.minimum(best, d.amin(-1))
    return best
