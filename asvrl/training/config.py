"""PPO hyperparameters in one place: :class:`PPOConfig` (defaults: the paper, rsl_rl style).

:class:`~asvrl.training.PPO` takes its keyword defaults from here, and
:meth:`~asvrl.training.PPO.from_config` passes every field it has a keyword for.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["PPOConfig", "RESUMABLE_FIELDS", "PRESETS", "preset"]

#: PPOConfig.grad_clip and PPOConfig.backward values
GRAD_CLIPS = ("joint", "per_network")
BACKWARDS = ("autograd", "tall", "tall-reorder")

#: the only PPOConfig fields a resumed run may change
RESUMABLE_FIELDS = frozenset({"iterations", "checkpoint_every", "threads"})


def _finite(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"PPOConfig.{name} must be a finite number, got {value!r}")
    return value


@dataclass
class PPOConfig:
    """PPO hyperparameters (defaults: the paper, rsl_rl style). Every field is range-checked.

    Attributes:
        condition: the training condition of :mod:`asvrl.spec.conditions` (``"train"``: paper DR
            with the rate limiter; ``"train-norate"``; ``"train-authors"``, ``"train-authors-norate"``).
        num_envs: parallel envs (>= 1). iterations: PPO iterations (>= 1). steps_per_env: horizon per
            iteration (>= 1).
        epochs, minibatches: passes over each rollout and minibatches per pass (>= 1).
        clip: PPO ratio clip epsilon, also the value clip (> 0).
        value_coef: critic loss coefficient, L2 (>= 0). entropy_coef: entropy bonus (>= 0; authors' final: 0).
        gamma, lam: discount in (0, 1] and GAE lambda in [0, 1].
        lr: initial learning rate (> 0). schedule: ``"adaptive"`` (KL) or ``"fixed"``.
        desired_kl: KL target of the adaptive schedule (> 0).
        max_grad_norm: gradient-norm clip (> 0).
        init_std: initial action std (> 0). hidden: hidden layer widths of both networks (each >= 1).
        features: input feature layer of both networks (``"none"``: the paper's; ``"los"``: also the
            velocity along and across the line of sight, :class:`asvrl.nn.LineOfSightFeatures`; the
            policy still takes the 8-D observation).
        seed: seeds torch, the env and its transforms (>= 0).
        device: ``"cpu"`` or ``"cuda[:i]"``.
        checkpoint_every: iterations between checkpoints, and one at the end (>= 1).
        threads: torch intra-op threads (0: leave torch's default; >= 0).
        compile: ``torch.compile`` the networks used in the update (~10 s once, ~30 % faster).
        update_chunks: each minibatch's gradient is accumulated over this many equal chunks before
            its single optimizer step: the same update (up to float rounding), but the 64-wide
            activations of a chunk stay in cache on a CPU (~10 % faster at 49k samples).
        precision: ``"fp32"`` (the paper's) or ``"bf16"``: the networks' forward and backward in
            collection and update under bfloat16 autocast (float32 weights, optimizer, losses;
            ~1.6 x faster network passes on a CPU with AMX / AVX512-BF16, 10-20 % faster updates;
            runs the networks eagerly, ``compile`` is ignored; see RESULTS.md).
        grad_clip: how ``max_grad_norm`` is applied: ``"joint"`` (one norm over the actor's and the
            critic's gradients together: rsl_rl up to 3.x, one ``ActorCritic`` module, the library of
            the paper's time) or ``"per_network"`` (the actor and the critic clipped apart: rsl_rl
            4.x and later, ``rsl-rl-lib`` 5.5). With the value loss's large early gradients, a joint
            clip shrinks the actor's step; per network it learns in fewer iterations (RESULTS.md).
        backward: the networks' backward in the update (:class:`asvrl.training.networks.TallLinear`):
            ``"autograd"`` (torch's), ``"tall"`` (the value head's input gradient as a broadcast
            product: the same bits, faster) or ``"tall-reorder"`` (also the first layer's weight
            gradient summed in the faster order: float rounding apart from ``"tall"``). fp32 only
            (``precision="bf16"`` keeps autocast's backward).
    """

    condition: str = "train"
    num_envs: int = 4096
    iterations: int = 200
    steps_per_env: int = 48
    epochs: int = 5
    minibatches: int = 4
    clip: float = 0.2
    value_coef: float = 1.0
    entropy_coef: float = 0.0
    gamma: float = 0.99
    lam: float = 0.95
    lr: float = 5e-4
    schedule: str = "adaptive"
    desired_kl: float = 0.01
    max_grad_norm: float = 1.0
    init_std: float = 1.0
    hidden: tuple[int, ...] = (64, 64)
    features: str = "none"
    seed: int = 0
    device: str = "cpu"
    checkpoint_every: int = 50
    threads: int = 0
    compile: bool = True
    update_chunks: int = 2
    precision: str = "fp32"
    grad_clip: str = "joint"
    backward: str = "tall-reorder"

    def __post_init__(self) -> None:
        for name in ("num_envs", "iterations", "steps_per_env", "epochs", "minibatches", "checkpoint_every",
                     "update_chunks"):  # fmt: skip
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"PPOConfig.{name} must be an integer >= 1, got {v!r}")
        for name in ("seed", "threads"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ValueError(f"PPOConfig.{name} must be an integer >= 0, got {v!r}")
        for name in ("clip", "lr", "desired_kl", "max_grad_norm", "init_std"):
            if _finite(name, getattr(self, name)) <= 0:
                raise ValueError(f"PPOConfig.{name} must be > 0, got {getattr(self, name)}")
        for name in ("value_coef", "entropy_coef"):
            if _finite(name, getattr(self, name)) < 0:
                raise ValueError(f"PPOConfig.{name} must be >= 0, got {getattr(self, name)}")
        if not 0.0 < _finite("gamma", self.gamma) <= 1.0:
            raise ValueError(f"PPOConfig.gamma must be in (0, 1], got {self.gamma}")
        if not 0.0 <= _finite("lam", self.lam) <= 1.0:
            raise ValueError(f"PPOConfig.lam must be in [0, 1], got {self.lam}")
        from asvrl.nn import FEATURES

        if self.features not in FEATURES:
            raise ValueError(f"PPOConfig.features must be one of {list(FEATURES)}, got {self.features!r}")
        if self.precision not in ("fp32", "bf16"):
            raise ValueError(f"PPOConfig.precision must be 'fp32' or 'bf16', got {self.precision!r}")
        if self.grad_clip not in GRAD_CLIPS:
            raise ValueError(f"PPOConfig.grad_clip must be one of {list(GRAD_CLIPS)}, got {self.grad_clip!r}")
        if self.backward not in BACKWARDS:
            raise ValueError(f"PPOConfig.backward must be one of {list(BACKWARDS)}, got {self.backward!r}")
        if self.schedule not in ("adaptive", "fixed"):
            raise ValueError(f"schedule must be 'adaptive' or 'fixed', got {self.schedule!r}")
        if not self.hidden or any(isinstance(h, bool) or not isinstance(h, int) or h < 1 for h in self.hidden):
            raise ValueError(f"PPOConfig.hidden must be layer widths >= 1, got {self.hidden!r}")
        if not isinstance(self.device, str) or not (self.device == "cpu" or self.device.startswith("cuda")):
            raise ValueError(f"PPOConfig.device must be 'cpu' or 'cuda[:i]', got {self.device!r}")
        if (self.num_envs * self.steps_per_env) % self.minibatches:
            raise ValueError("num_envs * steps_per_env must be divisible by minibatches")
        if (self.num_envs * self.steps_per_env // self.minibatches) % self.update_chunks:
            raise ValueError("the minibatch size must be divisible by update_chunks (>= 1)")


#: named training configurations: ``paper`` (the paper's: the defaults, used for every reproduction)
#: and ``fast`` (fewer envs and steps, a larger learning rate: a solving policy in a fraction of
#: the time on a CPU; found by the search in RESULTS.md, ``benchmarks/time_to_policy.py``)
PRESETS: dict[str, dict] = {
    "paper": {},
    "fast": {"num_envs": 512, "steps_per_env": 32, "epochs": 4, "minibatches": 2, "lr": 1e-3, "iterations": 300,
             "compile": False},
}


def preset(name: str, **overrides) -> PPOConfig:
    """The :data:`PRESETS` configuration ``name``, with ``overrides`` on top."""
    if name not in PRESETS:
        raise ValueError(f"unknown PPO preset {name!r}; known: {sorted(PRESETS)}")
    return PPOConfig(**{**PRESETS[name], **overrides})
