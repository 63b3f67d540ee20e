"""Simulated-perception goal: the paper's camera-in-the-loop goal estimate in stage 1."""

from __future__ import annotations

import math

import torch
from tensordict import TensorDictBase

from asvrl.perception.camera import CameraModel, pitched
from asvrl.perception.projection import NOISE_MODES, perceive_targets
from asvrl.transforms._common import OwnGenerator, StatefulTransform, Timed, reset_mask, rows

__all__ = ["PerceptionNoise"]


class PerceptionNoise(OwnGenerator, Timed, StatefulTransform):
    """The goal as the paper's simulated perception gives it.

    At each camera frame (``frame_rate`` Hz, every ``1 / (frame_rate control_dt)`` policy steps)
    the true ``goal`` is projected into the image with the camera model and the ``pose`` seen at
    this transform's place in the stack (put it directly above the env: the true pose), perturbed
    in the image plane, projected back onto the water with the nominal calibration (optionally
    off in pitch), stored in the world frame with the pose of that frame and held until the next
    frame. Between frames the policy sees the held world goal through its current pose (the
    observation is built from it). A goal outside the image, above the horizon or missed keeps the
    last estimate; at reset, an invisible goal starts from the true goal (the mission hands it over).

    State: ``perceived_goal`` [.., 2] and ``frame_clock`` [.., 1] (policy steps since the frame).

    Args:
        radius_px: image-plane noise radius R [px] (conditions 10-12: 5, 25, 50).
        camera: the camera (authors' calibration by default).
        frame_rate: detections per second.
        control_dt: policy period [s]; by default the period of the env it wraps.
        noise: ``"authors"`` (radius U(0, R), angle U(0, 2 pi), whole pixels) or ``"uniform"``.
        pitch_bias_deg: pitch error of the back-projection [deg].
        pitch_mode: ``"pure"`` rig pitch or the ``"authors"`` rotation-vector injection.
        miss_model: drop frames with p_drop(d) = sigmoid(0.4 d - 3)^0.99.
        seed: seed of the transform's own generator.
    """

    state_shapes = {"perceived_goal": (2,), "frame_clock": (1,)}

    def __init__(
        self,
        radius_px: float = 0.0,
        camera: CameraModel | None = None,
        frame_rate: float = 2.0,
        control_dt: float | None = None,
        noise: str = "authors",
        pitch_bias_deg: float = 0.0,
        pitch_mode: str = "pure",
        miss_model: bool = False,
        seed: int | None = None,
    ):
        for name, val in (("radius_px", radius_px), ("frame_rate", frame_rate), ("pitch_bias_deg", pitch_bias_deg)):
            if not math.isfinite(val):
                raise ValueError(f"PerceptionNoise: {name} must be finite, got {val}")
        if frame_rate <= 0:
            raise ValueError(f"frame_rate must be > 0, got {frame_rate}")
        if radius_px < 0:
            raise ValueError(f"radius_px must be >= 0, got {radius_px}")
        if noise not in NOISE_MODES:
            raise ValueError(f"noise must be one of {NOISE_MODES}, got {noise!r}")
        super().__init__(in_keys=["pose", "goal"], out_keys=["goal"])
        self.radius_px, self.noise, self.miss_model = float(radius_px), noise, bool(miss_model)
        self.camera = camera if camera is not None else CameraModel()
        self.bp_camera = (
            pitched(self.camera, math.radians(pitch_bias_deg), pitch_mode) if pitch_bias_deg else self.camera
        )
        self.frame_rate, self._control_dt_arg = float(frame_rate), control_dt
        if control_dt is not None:
            self._check_timing(control_dt)
        self._seed, self._gen = seed, None

    def _check_timing(self, dt: float) -> None:
        period = 1.0 / (self.frame_rate * dt)
        if round(period) < 1 or abs(round(period) - period) > 1e-9:
            raise ValueError(f"frame_rate {self.frame_rate} Hz must divide the policy rate {1 / dt:g} Hz")

    @property
    def period(self) -> int:
        """Policy steps between camera frames."""
        return int(round(1.0 / (self.frame_rate * self.control_dt)))

    def _frame(self, pose: torch.Tensor, goal: torch.Tensor):
        est, valid, _ = perceive_targets(
            self.camera, pose, goal, radius_px=self.radius_px, noise=self.noise, generator=self._g(pose.device),
            backprojection_camera=self.bp_camera, miss_model=self.miss_model,
        )  # fmt: skip
        return est, valid

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        held = tensordict.get("perceived_goal")
        clock = tensordict.get("frame_clock") + 1
        take = clock >= self.period
        # project only the envs whose camera frame is due (one in five at 2 Hz): the selection
        # costs one host sync, far less than projecting every env every step
        rows_ = take.reshape(-1).nonzero().squeeze(-1)
        if rows_.numel():
            flat_held = held.reshape(-1, 2)
            pose = next_tensordict.get("pose").reshape(-1, 3)[rows_]
            est, valid = self._frame(pose, next_tensordict.get("goal").reshape(-1, 2)[rows_])
            new = torch.where(valid.unsqueeze(-1), est, flat_held[rows_])
            held = flat_held.index_copy(0, rows_, new).reshape(held.shape)
        next_tensordict.set("frame_clock", torch.where(take, torch.zeros_like(clock), clock))
        next_tensordict.set("perceived_goal", held)
        next_tensordict.set("goal", held.clone())
        return next_tensordict

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        true_goal = tensordict_reset.get("goal")
        est, valid = self._frame(tensordict_reset.get("pose"), true_goal)
        held = torch.where(valid.unsqueeze(-1), est, true_goal)
        clock = torch.zeros(*held.shape[:-1], 1, device=held.device)
        prev = tensordict.get("perceived_goal", None) if tensordict is not None else None
        if prev is not None:
            mask = reset_mask(tensordict, held.shape[:-1], held.device)
            held = torch.where(rows(mask, held), held, prev)
            clock = torch.where(rows(mask, clock), clock, tensordict.get("frame_clock"))
        tensordict_reset.set("perceived_goal", held)
        tensordict_reset.set("frame_clock", clock)
        tensordict_reset.set("goal", held.clone())
        return tensordict_reset
