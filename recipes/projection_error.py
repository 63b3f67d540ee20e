"""The paper's projection-error study: ground error versus range for image-plane noise and pitch
errors, and what pitch compensation from the IMU attitude removes (beyond the paper).

1. Pixel noise: a target straight ahead at each range (from the camera), its pixel moved 10 px
   (5, 10, 25, 50) up the image, projected back with the calibration: the ground error.
2. Hull pitch of +-1 and +-2 deg with the fixed calibration, and with pitch compensation using the
   attitude measured by an IMU (0.1 deg noise).
3. The twin's own pitch motion: a 60 s run with speed changes and a 3 kg load placed at the bow
   after 20 s (trim); targets ahead at 3, 6 and 9 m seen through the live attitude, projected
   back with and without compensation.

    python recipes/projection_error.py [--out runs/projection]

Writes ``projection_error.csv``, ``projection_error_twin.csv`` and ``projection_error.png``.
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402

from asvrl.envs.twin import KingfisherTwin, TwinConfig  # noqa: E402
from asvrl.perception import CameraModel  # noqa: E402
from asvrl.perception.camera import with_attitude  # noqa: E402
from asvrl.perception.projection import perceive_targets  # noqa: E402

RANGES = np.round(np.arange(1.0, 14.01, 0.5), 2)


def pixel_noise_error(cam: CameraModel, r: float, px: float) -> float:
    x = cam.center[0] + r
    p, _ = cam.project_np(np.array([[x, 0.0, 0.0]]))
    xy, ok = cam.backproject_np(p + [0.0, -px])
    return float(np.linalg.norm(xy[0] - [x, 0.0])) if ok[0] else math.nan


def attitude_error(cam: CameraModel, targets: np.ndarray, hull: np.ndarray, est_attitude=None) -> np.ndarray:
    """Ground error of targets [K, 2] (body) seen with true hull (z, roll, pitch); back-projection
    with the fixed calibration, or compensated with ``est_attitude`` (roll, pitch)."""
    k = len(targets)
    bp = cam if est_attitude is None else with_attitude(cam, est_attitude[0], est_attitude[1], hull[0])
    w, valid, _ = perceive_targets(cam, torch.zeros(k, 3, dtype=torch.float64), torch.from_numpy(targets),
                                   hull=torch.from_numpy(np.tile(hull, (k, 1))), backprojection_camera=bp)  # fmt: skip
    err = (w.numpy() - targets)
    return np.where(valid.numpy(), np.linalg.norm(err, axis=1), np.nan)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="runs/projection")
    ap.add_argument("--imu-noise-deg", type=float, default=0.1)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cam = CameraModel()
    rng = np.random.default_rng(args.seed)
    rows = []
    for r in RANGES:
        row = {"range_m": r}
        for px in (5, 10, 25, 50):
            row[f"pixel_{px}px"] = pixel_noise_error(cam, r, px)
        tgt = np.array([[cam.center[0] + r, 0.0]])
        for deg in (-2, -1, 1, 2):
            hull = np.array([0.0, 0.0, math.radians(deg)])
            row[f"pitch_{deg:+d}deg"] = float(attitude_error(cam, tgt, hull)[0])
            est = hull[1:] + np.radians(args.imu_noise_deg) * rng.normal(size=(200, 2))
            row[f"pitch_{deg:+d}deg_compensated"] = float(np.nanmean([attitude_error(cam, tgt, hull, e)[0] for e in est[:40]]))
        rows.append(row)
    with open(out / "projection_error.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)

    # the twin's pitch: speed changes, then a bow load (trim)
    twin = KingfisherTwin(TwinConfig(seed=args.seed))
    twin.reset(velocity=(0.5, 0.0, 0.0))
    targets = np.array([[3.0, 0.0], [6.0, 0.0], [9.0, 0.0]])
    trow = []
    for k in range(600):
        t = k * 0.1
        if k == 200:
            twin.set_payload(mass=38.0, cog_xy=(0.05, 0.0))  # 3 kg in the bow net: CG 5 cm forward
        c = 0.8 if (k // 100) % 2 == 0 else 0.3
        twin.step((c, c))
        m = twin.measured()
        hull = twin.state.eta[2:5]
        fixed = attitude_error(cam, targets, hull)
        comp = attitude_error(cam, targets, hull, m["attitude"][:2])
        trow.append({"t": t, "pitch_deg": math.degrees(hull[2]), "roll_deg": math.degrees(hull[1]),
                     **{f"fixed_{int(d)}m": e for d, e in zip(targets[:, 0], fixed)},
                     **{f"compensated_{int(d)}m": e for d, e in zip(targets[:, 0], comp)}})  # fmt: skip
    with open(out / "projection_error_twin.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(trow[0]))
        w.writeheader()
        w.writerows(trow)

    fig, (a, b, c) = plt.subplots(1, 3, figsize=(15, 4))
    for px in (5, 10, 25, 50):
        a.plot(RANGES, [r[f"pixel_{px}px"] for r in rows], label=f"{px} px")
    a.set(xlabel="range from the camera [m]", ylabel="ground error [m]", title="image-plane error", yscale="log")
    a.legend()
    for deg in (-2, -1, 1, 2):
        b.plot(RANGES, [r[f"pitch_{deg:+d}deg"] for r in rows], label=f"pitch {deg:+d} deg")
        b.plot(RANGES, [r[f"pitch_{deg:+d}deg_compensated"] for r in rows], "--", label=f"{deg:+d} deg compensated")
    b.set(xlabel="range from the camera [m]", ylabel="ground error [m]", title="hull pitch", yscale="log")
    b.legend(fontsize=7)
    t = [r["t"] for r in trow]
    for d in (3, 6, 9):
        c.plot(t, [r[f"fixed_{d}m"] for r in trow], label=f"{d} m fixed")
        c.plot(t, [r[f"compensated_{d}m"] for r in trow], "--", label=f"{d} m compensated")
    c.set(xlabel="time [s]", ylabel="ground error [m]", title="twin: speed changes, bow load at 20 s", yscale="log")
    c.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "projection_error.png", dpi=110)

    def at(r):
        return next(x for x in rows if abs(x["range_m"] - r) < 1e-9)

    print("10 px: " + ", ".join(f"{r:g} m -> {at(r)['pixel_10px']:.2f} m" for r in (2, 6, 9, 14)))
    print("pitch 2 deg at 6 m: fixed %.2f m, compensated %.3f m" % (at(6)["pitch_+2deg"], at(6)["pitch_+2deg_compensated"]))
    for d in (3, 6, 9):
        f_ = np.nanmean([r[f"fixed_{d}m"] for r in trow])
        c_ = np.nanmean([r[f"compensated_{d}m"] for r in trow])
        print(f"twin, target at {d} m: mean error fixed {f_:.3f} m, compensated {c_:.3f} m ({f_ / c_:.1f} x less)")


if __name__ == "__main__":
    main()
