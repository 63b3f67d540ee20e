"""The deployment bundle: controller, perception and arbitration as TorchScript, plus a manifest.

:func:`export_bundle` writes one directory per deployment; every ``.pt`` file loads with plain
``torch.jit.load`` in a process that never imports asvrl:

* ``controller.pt``: ``forward(pose [B, 3], velocity [B, 3], goal [B, 2], prev_command [B, 2])
  -> command [B, 2]``: the 8-D observation builder (goal bearing and distance in the body frame),
  the deployed policy (distance clip, mean network, clamp to [-1, 1]); a row with any non-finite
  input gives the zero command.
* ``perception.pt``: ``glare_suppressed(raw [2H, 2W] uint8/float) -> [H, W, 3]`` (I_min on the four
  polarizer mosaics, then a bilinear RGGB demosaic: the library's ``"fast"`` mode, torch ops, runs
  on a GPU) and ``forward(pixels [N, 2], roll, pitch) -> (xy [N, 2] body-frame water points,
  valid [N])`` (Newton undistortion, the calibration, roll/pitch compensation baked in).
* ``arbiter.pt``: the paper's goal selection mu over fixed-size padded tensors (see
  :class:`ArbiterModule`), its memory as explicit state tensors in and out.
* ``manifest.yaml``: asvrl and torch versions, the training config, the calibration, the arbiter
  parameters, and the SHA-256 of every file; :func:`load_bundle` checks them.
"""

from __future__ import annotations

import hashlib
import math
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any, Optional

import torch
import torch.nn.functional as F
import yaml
from torch import Tensor, nn

from asvrl.integration.waypoints import next_waypoint
from asvrl.perception.camera import CameraModel
from asvrl.spec.io import atomic_write_text

__all__ = ["ControllerModule", "PerceptionModule", "ArbiterModule", "export_bundle", "load_bundle", "BundleError",
           "SOURCE_WAYPOINT", "SOURCE_DETECTION", "SOURCE_DONE", "BUNDLE_FILES"]  # fmt: skip

SOURCE_WAYPOINT, SOURCE_DETECTION, SOURCE_DONE = 0, 1, 2
BUNDLE_FILES = ("controller.pt", "perception.pt", "arbiter.pt")


#: each module's call, as data in the manifest (TorchScript keeps no docstrings): frames are this
#: library's (world x, y in metres with psi counter-clockwise from x; body x forward, y left; z up)
SIGNATURES = {
    "controller.pt": {
        "call": "forward(pose, velocity, goal, prev_command, ranges=None) -> command; checked(...) -> (command, policy_failed)",
        "inputs": {"pose": "[..., 3] world x, y [m], psi [rad]", "velocity": "[..., 3] body u, v [m/s], r [rad/s]",
                   "goal": "[..., 2] world x, y [m]", "prev_command": "[..., 2] left, right in [-1, 1] (the last sent)",
                   "ranges": "[..., B] finite range beams [m] at the manifest's ranges.angles (only a policy with beams: "
                             "without them its command is zero)"},
        "outputs": {"command": "[..., 2] float32 left, right in [-1, 1], zero where an input or the policy is not finite",
                    "policy_failed": "[..., 1] bool (checked only): the policy's own output was not finite"},
    },
    "perception.pt": {
        "call": "forward(pixels, roll, pitch) -> (xy, valid)",
        "inputs": {"pixels": "[N, 2] image u (right), v (down) [px] of one image", "roll": "float hull roll [rad] at the image time",
                   "pitch": "float hull pitch [rad] at the image time"},
        "outputs": {"xy": "[N, 2] float64 water points in the level body frame (x forward, y left) [m]; NaN where not valid",
                    "valid": "[N] bool: inside the image and below the horizon"},
    },
    "arbiter.pt": {
        "call": "forward(t, pose, det_xy, det_stamp, det_valid, mem_xy, mem_stamp, mem_valid, tour, waypoints, laps) "
                "-> (goal, source, mem_xy, mem_stamp, mem_valid, tour); initial_state() -> (mem_xy, mem_stamp, mem_valid, tour)",
        "inputs": {"t": "float mission time [s]", "pose": "[3] world x, y [m], psi [rad]",
                   "det_xy": "[M, 2] world detections [m]", "det_stamp": "[M] image times [s]", "det_valid": "[M] bool",
                   "mem_xy, mem_stamp, mem_valid": "the memory the previous call returned (capacity C rows)",
                   "tour": "[2] int64 waypoint index, lap", "waypoints": "[W, 2] world [m]", "laps": "int"},
        "outputs": {"goal": "[2] float64 world [m], NaN when the tour is done",
                    "source": "int: 0 waypoint, 1 detection, 2 done", "mem_*, tour": "the state for the next call"},
    },
}  # fmt: skip


class BundleError(RuntimeError):
    """A bundle directory that is incomplete, altered or from an incompatible version."""


class ControllerModule(nn.Module):
    """Measured pose, velocity, world goal and previous command (and, for a policy that reads range
    beams, the beams [m]) -> clamped thruster command.

    Always finite in [-1, 1]: a non-finite input or policy output gives zero (``checked`` also says
    which rows were zeroed for a non-finite policy output, so the runtime can log it). A policy
    with beams given none gets zero too (``num_beams`` says how many it reads)."""

    def __init__(self, policy: nn.Module, num_beams: int = 0, max_range: float = 10.0):
        super().__init__()
        self.policy = policy
        self.num_beams, self.max_range = int(num_beams), float(max_range)

    def forward(self, pose: Tensor, velocity: Tensor, goal: Tensor, prev_command: Tensor,
                ranges: Optional[Tensor] = None) -> Tensor:  # noqa: UP045 (TorchScript)  # fmt: skip
        return self.checked(pose, velocity, goal, prev_command, ranges)[0]

    @torch.jit.export
    def checked(self, pose: Tensor, velocity: Tensor, goal: Tensor, prev_command: Tensor,
                ranges: Optional[Tensor] = None) -> tuple[Tensor, Tensor]:  # noqa: UP045 (TorchScript)  # fmt: skip
        """``(command, policy_failed)``: ``policy_failed`` [..., 1] is true where the policy's own
        output was not finite (the command there is zero)."""
        pose, velocity, goal, prev = pose.float(), velocity.float(), goal.float(), prev_command.float()
        dx, dy = goal[..., 0] - pose[..., 0], goal[..., 1] - pose[..., 1]
        c, s = torch.cos(pose[..., 2]), torch.sin(pose[..., 2])
        bx, by = c * dx + s * dy, -s * dx + c * dy
        d = torch.hypot(bx, by)
        beta = torch.atan2(by, bx)
        obs = torch.stack((prev[..., 0], prev[..., 1], velocity[..., 0], velocity[..., 1], velocity[..., 2],
                           torch.cos(beta), torch.sin(beta), d), -1)  # fmt: skip
        ok = torch.isfinite(obs).all(-1, keepdim=True)
        if self.num_beams > 0:
            if ranges is None or ranges.shape[-1] != self.num_beams:
                beams = torch.zeros(obs.shape[:-1] + (self.num_beams,), dtype=obs.dtype, device=obs.device)
                ok = torch.zeros_like(ok)  # a policy that reads beams, given none (or the wrong count): zero
            else:
                beams = ranges.float().expand(obs.shape[:-1] + (self.num_beams,)) / self.max_range
                ok = ok & torch.isfinite(beams).all(-1, keepdim=True) & (beams >= 0).all(-1, keepdim=True)
            obs = torch.cat((obs, beams), -1)
        raw = self.policy(torch.nan_to_num(obs, nan=0.0, posinf=0.0, neginf=0.0))
        failed = ok & ~torch.isfinite(raw).all(-1, keepdim=True)
        out = torch.where(ok & ~failed, raw.clamp(-1.0, 1.0), torch.zeros_like(raw))
        return out.detach(), failed


class PerceptionModule(nn.Module):
    """Glare suppression of a raw mosaic, and pixels -> body-frame water points with attitude."""

    def __init__(self, camera: CameraModel):
        super().__init__()
        f64 = torch.float64
        self.register_buffer("K", torch.tensor([camera.fx, camera.fy, camera.cx, camera.cy], dtype=f64))
        self.register_buffer("dist", torch.tensor(camera.dist, dtype=f64))
        self.register_buffer("R", torch.tensor(camera.R, dtype=f64))
        self.register_buffer("C", torch.tensor(camera.center, dtype=f64))
        self.width, self.height, self.iters = int(camera.width), int(camera.height), int(camera.newton_iterations)

    @torch.jit.export
    def glare_suppressed(self, raw: Tensor) -> Tensor:
        """I_min [H, W, 3] (BGR, float in the raw's grey levels, clipped to >= 0) of a raw mosaic."""
        if raw.dim() != 2 or raw.shape[0] < 4 or raw.shape[1] < 4 or raw.shape[0] % 4 != 0 or raw.shape[1] % 4 != 0:
            raise ValueError(f"raw mosaic must be 2-D with sides divisible by 4 (and at least 4), got {raw.shape}")
        i90, i45 = raw[0::2, 0::2].float(), raw[0::2, 1::2].float()
        i135, i0 = raw[1::2, 0::2].float(), raw[1::2, 1::2].float()
        m = (0.25 * (i0 + i45 + i90 + i135) - 0.5 * torch.hypot(i0 - i90, i45 - i135)).clamp(min=0.0)  # RGGB
        h, w = m.shape[0], m.shape[1]
        yy = torch.arange(h, device=m.device).view(h, 1) % 2
        xx = torch.arange(w, device=m.device).view(1, w) % 2
        r_site = (yy == 0) & (xx == 0)
        b_site = (yy == 1) & (xx == 1)
        g_site = ~(r_site | b_site)
        p = F.pad(m.view(1, 1, h, w), (1, 1, 1, 1), mode="reflect")[0, 0]
        up, down, left, right = p[:-2, 1:-1], p[2:, 1:-1], p[1:-1, :-2], p[1:-1, 2:]
        cross = 0.25 * (up + down + left + right)
        diag = 0.25 * (p[:-2, :-2] + p[:-2, 2:] + p[2:, :-2] + p[2:, 2:])
        horiz, vert = 0.5 * (left + right), 0.5 * (up + down)
        g = torch.where(g_site, m, cross)
        # at a G site of an R row the R neighbours are left/right, of a B row up/down
        r = torch.where(r_site, m, torch.where(b_site, diag, torch.where(yy == 0, horiz, vert)))
        b = torch.where(b_site, m, torch.where(r_site, diag, torch.where(yy == 1, horiz, vert)))
        return torch.stack((b, g, r), -1)

    def forward(self, pixels: Tensor, roll: float, pitch: float) -> tuple[Tensor, Tensor]:
        """Pixels [N, 2] of an image taken at hull roll/pitch [rad] -> level-frame water points."""
        px = pixels.to(torch.float64)
        fx, fy, cx, cy = self.K[0], self.K[1], self.K[2], self.K[3]
        k1, k2, p1, p2, k3 = self.dist[0], self.dist[1], self.dist[2], self.dist[3], self.dist[4]
        tx, ty = (px[:, 0] - cx) / fx, (px[:, 1] - cy) / fy
        x, y = tx.clone(), ty.clone()
        for _ in range(self.iters):
            r2 = x * x + y * y
            radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
            drad = k1 + r2 * (2 * k2 + 3 * k3 * r2)
            ex = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x) - tx
            ey = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y - ty
            jxx = radial + 2 * x * x * drad + 2 * p1 * y + 6 * p2 * x
            jxy = 2 * x * y * drad + 2 * p1 * x + 2 * p2 * y
            jyy = radial + 2 * y * y * drad + 6 * p1 * y + 2 * p2 * x
            det = jxx * jyy - jxy * jxy
            x = x - (jyy * ex - jxy * ey) / det
            y = y - (-jxy * ex + jxx * ey) / det
        ray_c = torch.stack((x, y, torch.ones_like(x)), -1)
        cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
        # hull -> level: R_a = Ry(pitch) Rx(roll); the camera seen from the level frame: R R_a^T
        r_a = torch.tensor([[cp, sp * sr, sp * cr], [0.0, cr, -sr], [-sp, cp * sr, cp * cr]], dtype=torch.float64,
                           device=px.device)  # fmt: skip
        ray = ray_c @ self.R @ r_a.T  # (R_a R^T ray_c)^T
        c = r_a @ self.C
        inside = (px[:, 0] >= 0) & (px[:, 0] < self.width) & (px[:, 1] >= 0) & (px[:, 1] < self.height)
        valid = (ray[:, 2] < -1e-12) & inside & torch.isfinite(px).all(-1)
        lam = -c[2] / torch.where(valid, ray[:, 2], -torch.ones_like(ray[:, 2]))
        xy = c[:2] + lam.unsqueeze(-1) * ray[:, :2]
        return torch.where(valid.unsqueeze(-1), xy, torch.full_like(xy, float("nan"))), valid


class ArbiterModule(nn.Module):
    """The paper's mu (as :class:`asvrl.integration.NearestEligibleArbiter`) on padded tensors.

    ``forward(t, pose [3], det_xy [N, 2], det_stamp [N], det_valid [N], mem_xy [M, 2],
    mem_stamp [M], mem_valid [M], tour [2] = (k, lap), waypoints [K, 2], laps) -> (goal [2],
    source, mem_xy, mem_stamp, mem_valid, tour)``; ``source`` is 0 (waypoint), 1 (detection) or 2
    (done: goal NaN). The waypoints are an input (the mission plan is data, not compiled in).
    :meth:`initial_state` gives the empty memory, which holds at most ``capacity`` detections
    (the newest are kept when it overflows). Invalid (padded) detection rows are ignored whatever
    they hold.
    """

    def __init__(self, tau_max: float = 5.0, r_z: float = 0.3, r_w: float = 1.5, r_d: float = 5.0, loop: bool = False,
                 capacity: int = 64):  # fmt: skip
        super().__init__()
        self.tau_max, self.r_z, self.r_w, self.r_d = float(tau_max), float(r_z), float(r_w), float(r_d)
        self.loop, self.capacity = bool(loop), int(capacity)

    @torch.jit.export
    def initial_state(self) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        m = self.capacity
        return (torch.zeros(m, 2, dtype=torch.float64), torch.zeros(m, dtype=torch.float64),
                torch.zeros(m, dtype=torch.bool), torch.zeros(2, dtype=torch.long))  # fmt: skip

    def forward(self, t: float, pose: Tensor, det_xy: Tensor, det_stamp: Tensor, det_valid: Tensor, mem_xy: Tensor,
                mem_stamp: Tensor, mem_valid: Tensor, tour: Tensor, waypoints: Tensor, laps: int = 1):  # fmt: skip
        p = pose.to(torch.float64)[:2]
        wps = waypoints.to(torch.float64)
        det_ok = det_valid & torch.isfinite(det_xy).all(-1) & torch.isfinite(det_stamp)
        xy = torch.cat((mem_xy, torch.where(det_ok.unsqueeze(-1), det_xy.to(torch.float64), 0.0)), 0)
        st = torch.cat((mem_stamp, torch.where(det_ok, det_stamp.to(torch.float64), 0.0)), 0)
        ok = torch.cat((mem_valid, det_ok), 0)
        ok = ok & (t - st <= self.tau_max + 1e-9)
        ok = ok & ~(torch.hypot(xy[:, 0] - p[0], xy[:, 1] - p[1]) <= self.r_z)
        k, lap = int(tour[0]), int(tour[1])
        n_wp = wps.shape[0]
        if k < n_wp and float(torch.hypot(wps[k, 0] - p[0], wps[k, 1] - p[1])) <= self.r_w:
            k, lap = next_waypoint(k, lap, n_wp, laps, self.loop)
        key = torch.where(ok, st, torch.full_like(st, -1.0e300))
        order = torch.argsort(key, stable=True)[-self.capacity :]
        new_xy, new_st, new_ok = xy[order], st[order], ok[order]
        tour_out = torch.tensor([k, lap], dtype=torch.long)
        if n_wp == 0:
            return torch.full((2,), float("nan"), dtype=torch.float64), 2, new_xy, new_st, new_ok, tour_out
        w = wps[min(k, n_wp - 1)]
        elig = ok & (torch.hypot(xy[:, 0] - w[0], xy[:, 1] - w[1]) <= self.r_d)
        if bool(elig.any()):
            dist = torch.where(elig, torch.hypot(xy[:, 0] - p[0], xy[:, 1] - p[1]), torch.full_like(st, float("inf")))
            i = int(torch.argmin(dist))
            goal, source = xy[i].clone(), 1  # SOURCE_DETECTION
        elif k >= n_wp:
            goal, source = torch.full((2,), float("nan"), dtype=torch.float64), 2  # SOURCE_DONE
        else:
            goal, source = w.clone(), 0  # SOURCE_WAYPOINT
        return goal, source, new_xy, new_st, new_ok, tour_out


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


#: the optional ONNX policy of a bundle (the authors' ROS 2 agent contract)
ONNX_FILE = "policy.onnx"


def _policy_module(policy) -> nn.Module:
    from asvrl.deploy.export import policy_module

    return policy_module(policy)


def _timing(timing, training_config):
    from asvrl.deploy.contract import TimingContract

    if timing is not None:
        return timing if isinstance(timing, TimingContract) else TimingContract.from_dict(timing)
    cond = (training_config or {}).get("condition")
    if isinstance(cond, dict):
        from asvrl.spec.conditions import Condition
        from asvrl.spec.io import from_dict

        return TimingContract.from_condition(from_dict(Condition, cond))
    return TimingContract()


def export_bundle(policy, out_dir: str | Path, camera: CameraModel | None = None, arbiter=None,
                  training_config: dict[str, Any] | None = None, capacity: int = 64, onnx: bool = False,
                  timing=None, ranges=None) -> Path:  # fmt: skip
    """Writes ``controller.pt``, ``perception.pt``, ``arbiter.pt`` and ``manifest.yaml`` (and, with
    ``onnx``, ``policy.onnx``: the policy as the authors' ROS 2 agent loads it, see
    :func:`asvrl.deploy.export_onnx`; checksummed in the manifest like the rest).

    Args:
        policy: a ``policy.pt`` / ``checkpoint.pt`` path, a loaded TorchScript policy or an actor.
        out_dir: the bundle directory (created).
        camera: the calibrated camera (default: the authors' calibration).
        arbiter: a :class:`~asvrl.integration.NearestEligibleArbiter` whose parameters are baked in
            (default: the paper's defaults).
        training_config: recorded in the manifest (e.g. the run's ``config.yaml`` as a dict).
        capacity: the arbiter's detection memory size.
        timing: the :class:`~asvrl.deploy.contract.TimingContract` the policy was trained and
            evaluated with (default: from ``training_config``'s condition when it has one, else
            the rate-limited paper policy's: 10 Hz, poses at most 1 s old, no localization delay,
            0.25 s detection latency, slew 1 /s), written to the manifest's ``timing``.
        ranges: the :class:`~asvrl.spec.obstacles.RangeSensorSpec` of a policy that reads range
            beams (default: the training condition's, from ``training_config``); the manifest's
            ``ranges`` states the beam count, their body angles, the maximum range and how old a
            scan may be (the pose timeout of ``timing``). A policy reading more than the 8 capture
            inputs without a sensor spec is refused.

    The bundle is written into a new folder beside ``out_dir`` and swapped in when complete: a
    crash or an error mid-write leaves the previous bundle as it was.
    """

    final = Path(out_dir)
    if final.exists() and not final.is_dir():
        raise ValueError(f"export_bundle: {final} is a file, not a bundle folder")
    final.parent.mkdir(parents=True, exist_ok=True)
    # written beside, then swapped in: a crash mid-write leaves the previous bundle whole
    out = Path(tempfile.mkdtemp(prefix=f".{final.name}.", suffix=".new", dir=final.parent))
    out.chmod(0o755)  # a plain folder once swapped in (mkdtemp makes it 0700)
    try:
        _write_bundle(out, policy, camera, arbiter, training_config, capacity, onnx, timing, ranges)
    except BaseException:
        shutil.rmtree(out, ignore_errors=True)
        raise
    _swap_in(out, final)
    return final


def _swap_in(new: Path, final: Path) -> None:
    """``new`` takes ``final``'s place: the old folder is renamed aside first, removed last."""
    old = None
    if final.exists():
        old = final.with_name(f".{final.name}.{os.getpid()}.old")
        shutil.rmtree(old, ignore_errors=True)
        final.rename(old)
    new.rename(final)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _write_bundle(out: Path, policy, camera, arbiter, training_config, capacity, onnx, timing, ranges=None) -> None:
    import asvrl
    from asvrl.integration import NearestEligibleArbiter

    cam = camera if camera is not None else CameraModel()
    arb = arbiter if arbiter is not None else NearestEligibleArbiter()
    params = arb.params()
    pol = _policy_module(policy)
    from asvrl.deploy.contract import ranges_manifest

    beams = ranges_manifest(pol, ranges, training_config)
    modules = {
        "controller.pt": ControllerModule(pol, beams["num_beams"] if beams else 0,
                                          beams["max_range"] if beams else 10.0).eval(),
        "perception.pt": PerceptionModule(cam).eval(),
        "arbiter.pt": ArbiterModule(params["tau_max"], params["r_z"], params["r_w"], params["r_d"], params["loop"],
                                    capacity).eval(),  # fmt: skip
    }
    for name, mod in modules.items():
        torch.jit.script(mod).save(str(out / name))
    names = list(modules)
    if onnx:
        from asvrl.deploy.export import export_onnx

        export_onnx(policy, out / ONNX_FILE)
        names.append(ONNX_FILE)
    manifest = {
        "format": 1,
        "asvrl_version": asvrl.__version__ if hasattr(asvrl, "__version__") else "unknown",
        "torch_version": str(torch.__version__),
        "training_config": training_config or {},
        "calibration": {"fx": cam.fx, "fy": cam.fy, "cx": cam.cx, "cy": cam.cy, "dist": list(cam.dist),
                        "rvec": list(cam.rvec), "tvec": list(cam.tvec), "width": cam.width, "height": cam.height},
        "arbiter": {**params, "capacity": int(capacity)},
        "timing": _timing(timing, training_config).to_dict(),
        **({"ranges": beams} if beams else {}),
        "signatures": {name: SIGNATURES[name] for name in BUNDLE_FILES},
        "files": {name: _sha256(out / name) for name in names},
    }  # fmt: skip
    atomic_write_text(out / "manifest.yaml", yaml.safe_dump(manifest, sort_keys=False))


def load_bundle(bundle_dir: str | Path, map_location: str = "cpu") -> tuple[dict[str, torch.jit.ScriptModule], dict]:
    """Loads and verifies a bundle: ``({"controller": .., "perception": .., "arbiter": ..}, manifest)``.

    Raises :class:`BundleError` for a missing file, a checksum mismatch or an unknown format;
    the manifest is read with ``yaml.safe_load``."""
    d = Path(bundle_dir)
    mpath = d / "manifest.yaml"
    if not mpath.is_file():
        raise BundleError(f"{d}: no manifest.yaml (not a bundle directory)")
    try:
        manifest = yaml.safe_load(mpath.read_text())
    except (yaml.YAMLError, UnicodeDecodeError, OSError) as e:
        raise BundleError(f"{mpath}: not readable YAML ({type(e).__name__}: {e})") from e
    if not isinstance(manifest, dict) or manifest.get("format") != 1:
        raise BundleError(f"{mpath}: unknown bundle format {manifest.get('format') if isinstance(manifest, dict) else None!r}")
    files = manifest.get("files")
    if not isinstance(files, dict):
        raise BundleError(f"{mpath}: 'files' must map each bundle file to its SHA-256, got {type(files).__name__}")
    mods = {}
    for name in BUNDLE_FILES:
        p = d / name
        if not p.is_file():
            raise BundleError(f"{d}: {name} is missing")
        want = files.get(name)
        got = _sha256(p)
        if want != got:
            raise BundleError(f"{p}: SHA-256 {got[:12]}... does not match the manifest ({str(want)[:12]}...)")
        try:
            mods[name[:-3]] = torch.jit.load(str(p), map_location=map_location)
        except Exception as e:  # noqa: BLE001 - whatever TorchScript raises, the file is named
            raise BundleError(f"{p}: not a loadable TorchScript module ({type(e).__name__}: {e})") from e
    if "timing" in manifest:  # bundles since the timing contract: it must be one
        from asvrl.deploy.contract import TimingContract

        try:
            TimingContract.from_dict(manifest["timing"])
        except (TypeError, ValueError) as e:
            raise BundleError(f"{mpath}: timing: {e}") from e
    if ONNX_FILE in files:  # optional: verified when the manifest lists it
        p = d / ONNX_FILE
        if not p.is_file() or _sha256(p) != files[ONNX_FILE]:
            raise BundleError(f"{p}: missing or its SHA-256 does not match the manifest")
    return mods, manifest
