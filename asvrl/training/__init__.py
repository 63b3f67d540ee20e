"""PPO training of the capture policy (torchrl ClipPPOLoss + GAE, rsl_rl semantics). Names load
on first use (:mod:`asvrl._lazy`): ``PPOConfig`` alone (a command line's parser) imports no torch."""

from asvrl._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    "PPO": "algorithm", "PPOConfig": "config", "RESUMABLE_FIELDS": "config", "load_run_config": "ppo",
    "TrainResult": "ppo", "train": "ppo", "LOG_COLUMNS": "ppo", "GaussianActor": "networks", "Critic": "networks",
    "make_actor_critic": "networks", "mlp": "networks", "adaptive_lr": "schedule", "gaussian_kl": "schedule",
})  # fmt: skip
