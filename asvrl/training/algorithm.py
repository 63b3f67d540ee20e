"""The PPO algorithm as one class (the rsl_rl shape) on torchrl's ``ClipPPOLoss`` and ``GAE``.

rsl_rl semantics where they matter: values computed once, during collection (for the observation
and the pre-reset next observation); GAE with time-outs bootstrapped (truncation is not
termination); advantages normalised once per rollout; one shuffle reused across the epochs; grad-norm
clip; the adaptive-KL learning rate fed the analytic Gaussian KL of each minibatch before its step.

One definition of the policy distribution: :meth:`act` samples from, and takes log-probabilities
of, ``actor.distribution(loc, scale)``; the loss's ``ProbabilisticActor`` uses the same
``actor.distribution_class`` on the same (loc, scale), so the first minibatch's ratio is exactly 1.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import fields

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE

from asvrl.training.config import BACKWARDS, GRAD_CLIPS, PPOConfig
from asvrl.training.networks import Autocast, Critic, GaussianActor, make_actor_critic
from asvrl.training.schedule import adaptive_lr, gaussian_kl

__all__ = ["PPO"]

#: the paper configuration: the defaults of every hyperparameter keyword below
_PAPER = PPOConfig()

_STEP_KEYS = ("observation", "action", "action_log_prob", "old_loc", "old_scale", "state_value")
_NEXT_KEYS = ("state_value", "reward", "done", "terminated")


class PPO:
    """Clipped PPO for one batched env: collect with :meth:`act` / :meth:`process_env_step`, then
    :meth:`compute_returns` and :meth:`update` once per iteration.

    Args:
        num_envs, steps_per_env: rollout shape [N, T].
        epochs, minibatches: passes over each rollout and minibatches per pass.
        clip: ratio clip epsilon (also the value clip). value_coef, entropy_coef: loss weights.
        gamma, lam: discount and GAE lambda. lr: initial learning rate.
        schedule: ``"adaptive"`` (KL) or ``"fixed"``. desired_kl: the adaptive schedule's target.
        max_grad_norm: gradient-norm clip. grad_clip: ``"joint"`` or ``"per_network"`` (see
            :class:`~asvrl.training.PPOConfig`). backward: ``"autograd"``, ``"tall"`` or ``"tall-reorder"``.
        hidden, init_std: network widths and initial action std (ignored when ``actor`` is given).
        update_chunks: gradient accumulation chunks per minibatch (the same update).
        compile: ``torch.compile`` the networks used in the update.
        device: torch device.
        actor, critic: your own modules (a :class:`GaussianActor`-like ``obs -> (loc, scale)`` with
            ``distribution_class``, and ``obs -> value``).

    Examples:
        >>> algo = PPO(num_envs=4, steps_per_env=2, minibatches=2)
        >>> action = algo.act(torch.zeros(4, 8))
        >>> action.shape
        torch.Size([4, 2])
    """

    def __init__(self, num_envs: int, steps_per_env: int = _PAPER.steps_per_env, epochs: int = _PAPER.epochs,
                 minibatches: int = _PAPER.minibatches, clip: float = _PAPER.clip, value_coef: float = _PAPER.value_coef,
                 entropy_coef: float = _PAPER.entropy_coef, gamma: float = _PAPER.gamma, lam: float = _PAPER.lam,
                 lr: float = _PAPER.lr, schedule: str = _PAPER.schedule, desired_kl: float = _PAPER.desired_kl,
                 max_grad_norm: float = _PAPER.max_grad_norm, hidden=_PAPER.hidden, init_std: float = _PAPER.init_std,
                 update_chunks: int = 1, compile: bool = False, device: str | torch.device = "cpu", obs_dim: int = 8,
                 act_dim: int = 2, actor: GaussianActor | None = None, critic: Critic | None = None,
                 features: str = _PAPER.features, precision: str = _PAPER.precision,
                 grad_clip: str = _PAPER.grad_clip, backward: str = _PAPER.backward):  # fmt: skip
        self.num_envs, self.steps_per_env, self.epochs, self.minibatches = num_envs, steps_per_env, epochs, minibatches
        self.schedule, self.desired_kl, self.max_grad_norm = schedule, desired_kl, max_grad_norm
        self.update_chunks, self.device, self.lr = update_chunks, torch.device(device), lr
        if grad_clip not in GRAD_CLIPS or backward not in BACKWARDS:
            raise ValueError(f"grad_clip must be one of {GRAD_CLIPS} and backward one of {BACKWARDS}, "
                             f"got {grad_clip!r}, {backward!r}")  # fmt: skip
        self.grad_clip = grad_clip
        self.actor, self.critic, self.policy_module, value_module, self._recorder = make_actor_critic(
            obs_dim, act_dim, hidden, init_std, compile=compile, actor=actor, critic=critic, features=features,
            precision=precision,
        )
        for net in (self.actor, self.critic):  # the update's backward layout (your own modules keep theirs)
            if hasattr(net, "backward_layout") and precision == "fp32":  # bf16: autocast's own backward
                net.backward_layout = {"autograd": None, "tall": "tall", "tall-reorder": "reorder"}[backward]
        # collection runs the networks at the update's precision (the first epoch's ratio is then 1)
        self._actor_run = Autocast(self.actor) if precision == "bf16" else self.actor
        self._critic_run = Autocast(self.critic) if precision == "bf16" else self.critic
        self.actor.to(self.device)
        self.critic.to(self.device)
        self.loss_fn = ClipPPOLoss(
            self.policy_module, value_module, clip_epsilon=clip, entropy_bonus=entropy_coef > 0,
            entropy_coeff=entropy_coef, critic_coeff=value_coef, loss_critic_type="l2", clip_value=True,
            normalize_advantage=False,
        )  # fmt: skip
        self.gae = GAE(gamma=gamma, lmbda=lam, value_network=None)
        self.parameters = list(self.actor.parameters()) + list(self.critic.parameters())
        self.optimizer = torch.optim.Adam(self.parameters, lr=lr)
        self._clear()

    @classmethod
    def from_config(cls, cfg: PPOConfig, obs_dim: int = 8, act_dim: int = 2) -> PPO:
        """From a :class:`~asvrl.training.PPOConfig`: every field this class has a keyword for."""
        keys = inspect.signature(cls.__init__).parameters.keys() & {f.name for f in fields(cfg)}
        return cls(obs_dim=obs_dim, act_dim=act_dim, **{k: getattr(cfg, k) for k in keys})

    # ------------------------------------------------------------------ collection
    def _clear(self) -> None:
        self._steps: dict[str, list[torch.Tensor]] = {k: [] for k in (*_STEP_KEYS, *(f"next_{k}" for k in _NEXT_KEYS))}
        self._v_obs: torch.Tensor | None = None
        self.batch: TensorDictBase | None = None

    @torch.no_grad()
    def act(self, obs: torch.Tensor) -> torch.Tensor:
        """Samples actions ``[N, act_dim]`` for ``obs`` ``[N, obs_dim]`` and records the step."""
        loc, scale = self._actor_run(obs)
        dist = self.actor.distribution(loc, scale)
        action = dist.sample()
        if self._v_obs is None:
            self._v_obs = self._critic_run(obs)
        for k, v in zip(_STEP_KEYS, (obs, action, dist.log_prob(action), loc, scale, self._v_obs)):
            self._steps[k].append(v)
        return action

    @torch.no_grad()
    def process_env_step(self, next_td: TensorDictBase, obs_after_reset: torch.Tensor) -> None:
        """Records ``reward``, ``done``, ``terminated`` of the step and the value of its (pre-reset)
        next observation; the next step's value is that one, except where the env was reset."""
        v_next = self._critic_run(next_td["observation"])
        for k, v in (("reward", next_td["reward"]), ("done", next_td["done"]), ("terminated", next_td["terminated"]),
                     ("state_value", v_next)):  # fmt: skip
            self._steps[f"next_{k}"].append(v)
        d = next_td["done"].squeeze(-1)
        self._v_obs = v_next
        if d.any():  # evaluate the critic only on the rows that were reset
            idx = d.nonzero().squeeze(-1)
            self._v_obs = v_next.index_copy(0, idx, self._critic_run(obs_after_reset[idx]))

    @torch.no_grad()
    def compute_returns(self) -> TensorDictBase:
        """GAE over the recorded rollout, advantages normalised; returns the [N, T] batch."""
        s, n = self._steps, self.num_envs
        batch = TensorDict(
            {**{k: torch.stack(s[k], 1) for k in _STEP_KEYS},
             "next": {k: torch.stack(s[f"next_{k}"], 1) for k in _NEXT_KEYS}},
            batch_size=[n, len(s["observation"])], device=self.device,
        )  # fmt: skip
        batch["action_log_prob"] = batch["action_log_prob"].reshape(n, -1)
        self.gae(batch)
        adv = batch["advantage"]
        batch["advantage"] = (adv - adv.mean()) / (adv.std() + 1e-8)
        self.batch = batch
        return batch

    # ------------------------------------------------------------------ update
    def _minibatch_step(self, mb: TensorDictBase) -> tuple[float, float, float, float]:
        self.optimizer.zero_grad(set_to_none=True)
        k = self.update_chunks
        chunk = mb.shape[0] // k
        kl = clip_f = v_l = p_l = 0.0
        for c in range(k):
            part = mb[c * chunk : (c + 1) * chunk] if k > 1 else mb
            out = self.loss_fn(part)
            total = out["loss_objective"] + out["loss_critic"]
            if "loss_entropy" in out.keys():
                total = total + out["loss_entropy"]
            (total / k).backward()
            # analytic KL between rollout-time and current (pre-step) policy, from the loss's own forward
            loc_new, scale_new = (x.detach() for x in self._recorder.last)
            kl += float(gaussian_kl(part["old_loc"], part["old_scale"], loc_new, scale_new).mean())
            clip_f += float(out["clip_fraction"])
            v_l += float(out["loss_critic"].detach())
            p_l += float(out["loss_objective"].detach())
        if self.schedule == "adaptive":  # the lr of this minibatch's step, from its KL
            self.lr = adaptive_lr(self.lr, kl / k, self.desired_kl)
            for g in self.optimizer.param_groups:
                g["lr"] = self.lr
        if self.grad_clip == "joint":
            torch.nn.utils.clip_grad_norm_(self.parameters, self.max_grad_norm)
        else:  # rsl_rl >= 4: each network's gradient clipped on its own
            torch.nn.utils.clip_grad_norm_(list(self.actor.parameters()), self.max_grad_norm)
            torch.nn.utils.clip_grad_norm_(list(self.critic.parameters()), self.max_grad_norm)
        self.optimizer.step()
        return kl / k, clip_f / k, v_l / k, p_l / k

    def update(self) -> dict[str, float]:
        """Epochs x minibatches of clipped-PPO steps over one shuffle of the batch; clears the
        rollout. Returns mean ``kl``, ``clip_fraction``, ``value_loss``, ``policy_loss`` and the
        ``explained_variance`` of the rollout's values."""
        if self.batch is None:
            self.compute_returns()
        b = self.batch
        flat = b.reshape(-1)[torch.randperm(b.numel(), device=self.device)]  # one shuffle for every epoch
        mb_size = flat.shape[0] // self.minibatches
        stats = [self._minibatch_step(flat[i * mb_size : (i + 1) * mb_size])
                 for _ in range(self.epochs) for i in range(self.minibatches)]  # fmt: skip
        target, pred = flat["value_target"], flat["state_value"]
        var = target.var()
        out = {name: sum(s[j] for s in stats) / len(stats)
               for j, name in enumerate(("kl", "clip_fraction", "value_loss", "policy_loss"))}  # fmt: skip
        out["explained_variance"] = float(1.0 - (target - pred).var() / var) if var > 0 else math.nan
        out["mean_step_reward"] = float(b["next", "reward"].mean())
        self._clear()
        return out

    # ------------------------------------------------------------------ state
    def state_dict(self) -> dict:
        return {"actor": self.actor.state_dict(), "critic": self.critic.state_dict(),
                "optimizer": self.optimizer.state_dict(), "lr": self.lr, "actor_spec": self.actor.spec}  # fmt: skip

    def load_state_dict(self, state: dict) -> None:
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.lr = float(state["lr"])
