"""PPO training of the capture policy (torchrl ClipPPOLoss + GAE, rsl_rl semantics)."""

from asvrl.training.networks import Critic, GaussianActor, make_actor_critic, mlp
from asvrl.training.ppo import LOG_COLUMNS, PPOConfig, TrainResult, train
from asvrl.training.schedule import adaptive_lr, gaussian_kl

__all__ = [
    "PPOConfig",
    "TrainResult",
    "train",
    "LOG_COLUMNS",
    "GaussianActor",
    "Critic",
    "make_actor_critic",
    "mlp",
    "adaptive_lr",
    "gaussian_kl",
]
