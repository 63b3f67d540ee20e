"""asvrl: learning-based control of autonomous surface vessels that collect floating waste."""

__version__ = "0.1.0"


def _register_gym_envs() -> None:
    """``asvrl/KingfisherCapture-v0`` and ``asvrl/KingfisherTwin-v0`` in gymnasium's registry, on
    ``import asvrl`` (entry points are import strings: nothing of the envs loads here). Both end an
    episode after 60 s (600 steps at 10 Hz; ``max_episode_steps``): give ``gym.make(...,
    max_episode_steps=N)`` with a longer ``task`` / ``episode_length_s``."""
    import gymnasium as gym

    if "asvrl/KingfisherCapture-v0" not in gym.registry:
        gym.register(id="asvrl/KingfisherCapture-v0", entry_point="asvrl.gym_envs:CaptureGymEnv",
                     vector_entry_point="asvrl.gym_envs:CaptureVectorEnv", max_episode_steps=600)  # fmt: skip
    if "asvrl/KingfisherTwin-v0" not in gym.registry:
        gym.register(id="asvrl/KingfisherTwin-v0", entry_point="asvrl.envs.twin.gym_env:KingfisherTwinEnv",
                     max_episode_steps=600)  # fmt: skip


_register_gym_envs()
