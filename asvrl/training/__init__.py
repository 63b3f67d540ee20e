"""PPO training of the capture policy (torchrl ClipPPOLoss + GAE, rsl_rl semantics)."""

from asvrl.training.algorithm import PPO
from asvrl.training.networks import Critic, GaussianActor, make_actor_critic, mlp
from asvrl.training.ppo import LOG_COLUMNS, RESUMABLE_FIELDS, PPOConfig, TrainResult, load_run_config, train
from asvrl.training.schedule import adaptive_lr, gaussian_kl

__all__ = [
    "PPO",
    "PPOConfig",
    "RESUMABLE_FIELDS",
    "load_run_config",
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
