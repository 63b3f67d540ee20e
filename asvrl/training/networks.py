"""Actor and critic of the paper (rsl_rl layout): 8 -> 64 -> 64 -> {2, 1}, ELU."""

from __future__ import annotations

import copy
import math

import torch
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.modules import IndependentNormal, ProbabilisticActor, ValueOperator

from asvrl.nn import mlp, policy_mlp

__all__ = ["mlp", "GaussianActor", "Critic", "OutputRecorder", "Autocast", "PRECISIONS", "make_actor_critic",
           "TallLinear", "run_net"]


class TallLinear(torch.autograd.Function):
    """``x W^T + b`` (the very ``addmm`` of ``nn.Linear``) with a backward laid out for a tall batch
    (tens of thousands of rows) through narrow layers on a CPU, where the default layout of two of
    the gradients is slow:

    - a layer with one output (the critic's value head): the input gradient ``dY [B, 1] @ W [1, n]``
      is an outer product, which ``mm`` with K = 1 runs ~4-6 x slower than the broadcast product
      ``dY * W``; that product is exactly what ``mm`` computes (one term per entry, no sum): the same
      bits;
    - a layer with fewer inputs than outputs (the first, 8 -> 64), when ``reorder`` is set: the weight
      gradient as ``(X^T dY)^T`` instead of ``dY^T X``, ~5 x faster here; the same sum over the batch
      in another order, so it differs from the default in float rounding (not the same bits).

    Every other gradient is the default's (``dY @ W``, ``dY^T X``, ``dY.sum(0)``).
    """

    @staticmethod
    def forward(x, weight, bias, reorder):
        return torch.addmm(bias, x, weight.t())

    @staticmethod
    def setup_context(ctx, inputs, output):
        x, weight, _, reorder = inputs
        ctx.save_for_backward(x, weight)
        ctx.reorder = reorder

    @staticmethod
    def backward(ctx, g):
        x, weight = ctx.saved_tensors
        gx = gw = gb = None
        if ctx.needs_input_grad[0]:
            gx = g * weight if weight.shape[0] == 1 else g.mm(weight)
        if ctx.needs_input_grad[1]:
            gw = x.t().mm(g).t() if ctx.reorder and weight.shape[1] < weight.shape[0] else g.t().mm(x)
        if ctx.needs_input_grad[2]:
            gb = g.sum(0)
        return gx, gw, gb, None


def run_net(net: nn.Sequential, x: torch.Tensor, reorder: bool = False) -> torch.Tensor:
    """``net(x)`` with each ``nn.Linear`` on a 2-D batch through :class:`TallLinear` (the same forward;
    the faster backward). ``reorder``: also reorder the first layer's weight gradient (rounding)."""
    for m in net:
        if type(m) is nn.Linear and x.dim() == 2 and m.bias is not None:
            x = TallLinear.apply(x, m.weight, m.bias, reorder)
        else:
            x = m(x)
    return x


class GaussianActor(nn.Module):
    """Gaussian policy with a state-independent learned log-std (std 1.0 at start).

    ``forward(obs) -> (loc, scale)``; :meth:`distribution` is the one definition of the policy's
    distribution: sampling during collection and the PPO loss both use
    :attr:`distribution_class` on these (loc, scale). :meth:`mean_network` and :attr:`spec` are
    what deployment exports (:func:`asvrl.deploy.export_controller`).
    """

    distribution_class = IndependentNormal

    def __init__(self, obs_dim: int = 8, act_dim: int = 2, hidden=(64, 64), init_std: float = 1.0,
                 activation: str = "ELU", features: str = "none"):  # fmt: skip
        super().__init__()
        if not (math.isfinite(init_std) and init_std > 0):
            raise ValueError(f"init_std must be positive and finite, got {init_std}")
        self.spec = {"obs_dim": int(obs_dim), "act_dim": int(act_dim), "hidden": [int(h) for h in hidden],
                     "activation": activation, "features": features}  # fmt: skip
        self.net = policy_mlp(obs_dim, hidden, act_dim, activation, features)
        self.log_std = nn.Parameter(torch.full((act_dim,), math.log(init_std)))
        #: the update's backward through :func:`run_net` (None: the default autograd of ``net``)
        self.backward_layout: str | None = None

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        loc = self.net(obs) if self.backward_layout is None else run_net(self.net, obs, self.backward_layout == "reorder")
        return loc, self.log_std.exp().expand_as(loc)

    def distribution(self, loc: torch.Tensor, scale: torch.Tensor) -> torch.distributions.Distribution:
        return self.distribution_class(loc, scale)

    def mean_network(self) -> nn.Sequential:
        """A detached CPU copy of the mean network (what the boat runs)."""
        return copy.deepcopy(self.net).cpu().float().eval()


class Critic(nn.Module):
    def __init__(self, obs_dim: int = 8, hidden=(64, 64), activation: str = "ELU", features: str = "none"):
        super().__init__()
        self.net = policy_mlp(obs_dim, hidden, 1, activation, features)
        #: as :attr:`GaussianActor.backward_layout`
        self.backward_layout: str | None = None

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs) if self.backward_layout is None else run_net(self.net, obs, self.backward_layout == "reorder")


class Autocast(nn.Module):
    """Runs ``module`` under ``torch.autocast`` in bfloat16 (matmuls and activations; on a CPU with
    AMX or AVX512-BF16 about 1.6 x faster for these 64-wide layers) and returns float32 outputs, so
    log-probabilities, ratios and losses stay in float32."""

    def __init__(self, module: nn.Module):
        super().__init__()
        self.module = module

    def forward(self, *args):
        with torch.autocast(device_type=args[0].device.type, dtype=torch.bfloat16):
            out = self.module(*args)
        return tuple(o.float() for o in out) if isinstance(out, tuple) else out.float()


#: the network precisions of PPOConfig.precision
PRECISIONS = ("fp32", "bf16")


class OutputRecorder(nn.Module):
    """Runs ``module`` and keeps its last output in ``last`` (lets the PPO update read the new
    (loc, scale) of a minibatch from the loss's own forward, instead of a second forward for the KL).
    """

    def __init__(self, module: nn.Module):
        super().__init__()
        self.module = module
        self.last = None

    def forward(self, *args):
        self.last = self.module(*args)
        return self.last


def make_actor_critic(
    obs_dim: int = 8, act_dim: int = 2, hidden=(64, 64), init_std: float = 1.0, compile: bool = False,
    actor: nn.Module | None = None, critic: nn.Module | None = None, features: str = "none", precision: str = "fp32",
):
    """The plain modules and their torchrl wrappers (for ``ClipPPOLoss``).

    With ``compile`` the wrappers call ``torch.compile``d views of the same modules (same
    parameters): on a 2-core CPU the fused ELU/bias kernels cut a 49k-sample minibatch's forward
    and backward by about a third, for ~10 s of compilation.

    ``actor`` / ``critic``: your own modules instead of the paper's. ``features``: an input
    feature layer of :data:`asvrl.nn.FEATURES` in both networks (``"none"``: the paper's).
    ``precision="bf16"``: the update's forward and backward run under bfloat16 autocast
    (:class:`Autocast`; float32 parameters, optimizer and loss), eagerly: ``compile`` is ignored
    there (the compiled bf16 graphs ran 10-20 % slower than eager bf16 on this CPU).

    Returns ``(actor, critic, policy_module, value_module, recorder)``; ``recorder.last`` holds the
    (loc, scale) of the policy module's last forward.
    """
    actor = actor if actor is not None else GaussianActor(obs_dim, act_dim, hidden, init_std, features=features)
    critic = critic if critic is not None else Critic(obs_dim, hidden, features=features)
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
    compile = compile and precision == "fp32"  # compiled bf16 graphs measured slower than eager bf16 here
    actor_view = torch.compile(actor) if compile else actor
    critic_view = torch.compile(critic) if compile else critic
    if precision == "bf16":
        actor_view, critic_view = Autocast(actor_view), Autocast(critic_view)
    recorder = OutputRecorder(actor_view)
    policy = ProbabilisticActor(
        TensorDictModule(recorder, in_keys=["observation"], out_keys=["loc", "scale"]),
        in_keys=["loc", "scale"],
        distribution_class=actor.distribution_class,
        return_log_prob=True,
        log_prob_key="action_log_prob",
    )
    value = ValueOperator(critic_view, in_keys=["observation"])
    return actor, critic, policy, value, recorder
