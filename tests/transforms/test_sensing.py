import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from torchrl.envs import Compose, TransformedEnv

from asvrl.envs import ASVEnv, TaskParams
from asvrl.transforms import CaptureObservation, LocalizationDelay

from .helpers import run_checklist


def test_delay_checklist():
    run_checklist(LocalizationDelay)


@settings(max_examples=6, deadline=None)
@given(st.integers(1, 4), st.integers(0, 3))
def test_delay_is_exact_k_step_shift_across_resets(k, seed):
    """Compare with an undelayed twin env: the delayed pose is the true pose k steps earlier,
    and right after a reset it is the reset state (never the previous episode)."""
    task = TaskParams(episode_length_s=0.7)  # resets every 7 steps
    plain = ASVEnv(num_envs=3, seed=seed, task=task)
    delayed = TransformedEnv(ASVEnv(num_envs=3, seed=seed, task=task),
                             Compose(LocalizationDelay(0.1 * k), CaptureObservation()))  # fmt: skip
    acts = torch.rand(20, 3, 2, generator=torch.Generator().manual_seed(seed)) * 2 - 1
    tp, td = plain.reset(), delayed.reset()
    true_hist = [tp["pose"].clone()]
    steps_in_ep = 0
    for a in acts:
        tp["action"], td["action"] = a, a
        tp_all, tp = plain.step_and_maybe_reset(tp)
        td_all, td = delayed.step_and_maybe_reset(td)
        steps_in_ep += 1
        true_hist.append(tp_all["next", "pose"].clone())
        seen = td_all["next", "pose"]
        start = len(true_hist) - 1 - steps_in_ep  # index of this episode's reset state
        expected = true_hist[max(len(true_hist) - 1 - k, start)]
        torch.testing.assert_close(seen, expected)
        if tp_all["next", "done"].any():
            assert tp_all["next", "done"].all()
            true_hist[-1] = tp["pose"].clone()  # the new episode's reset state
            steps_in_ep = 0
            torch.testing.assert_close(td["pose"], tp["pose"])


def test_delay_must_be_a_multiple_of_the_period():
    with pytest.raises(ValueError, match="multiple"):
        LocalizationDelay(0.15, control_dt=0.1)
    with pytest.raises(ValueError, match="positive"):
        LocalizationDelay(0.0)
    with pytest.raises(ValueError, match="positive"):
        LocalizationDelay(float("nan"))


def test_delay_is_in_seconds_whatever_the_task_decimation():
    from torchrl.envs import Compose, TransformedEnv

    from asvrl.envs import ASVEnv, TaskParams
    from asvrl.transforms import CaptureObservation

    # 0.2 s delay: one step at decimation 10 (0.2 s period), two at the default 0.1 s
    for task, steps in ((TaskParams(decimation=10), 1), (TaskParams(), 2), (TaskParams(physics_dt=0.01, decimation=10), 2)):
        env = TransformedEnv(ASVEnv(num_envs=2, seed=0, task=task), Compose(LocalizationDelay(0.2), CaptureObservation()))
        assert env.transform[0].steps == steps
        assert env.reset()["loc_delay_buffer"].shape == (2, steps, 6)
    with pytest.raises(ValueError, match="control_dt=0.1 s but the env it wraps runs its policy at 0.2 s"):
        env = TransformedEnv(ASVEnv(num_envs=2, seed=0, task=TaskParams(decimation=10)), LocalizationDelay(0.2, control_dt=0.1))
        env.reset()
