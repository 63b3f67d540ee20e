"""Range beams as transforms: the fan appended to the observation, its noise, dropout and latency,
the native auto-reset equal to torchrl's chain, and the condition that carries them."""

import math

import pytest
import torch
from torchrl.envs import Compose, TransformedEnv
from torchrl.envs.utils import check_env_specs

from asvrl.envs import ASVEnv
from asvrl.spec import TaskParams
from asvrl.spec.obstacles import LayoutSampler, RangeSensorSpec
from asvrl.transforms import (
    BeamObservation,
    CaptureObservation,
    Condition,
    RangeBeams,
    RangeLatency,
    RangeNoise,
    make_env,
)

TASK = TaskParams(obstacles=LayoutSampler(wall_probability=0.8, discs=(2, 6), max_discs=6))


def _stack(n, *middle, seed=0):
    return TransformedEnv(ASVEnv(num_envs=n, seed=seed, task=TASK),
                          Compose(RangeBeams(16, max_range=8.0), *middle, CaptureObservation(), BeamObservation()))  # fmt: skip


def test_beams_are_appended_and_agree_with_the_true_pose():
    env = _stack(6)
    check_env_specs(env)
    td = env.rollout(30, break_when_any_done=False)
    obs, ranges = td["next", "observation"], td["next", "ranges"]
    assert obs.shape == (6, 30, 24) and ranges.shape == (6, 30, 16)
    assert torch.allclose(obs[..., 8:], ranges / 8.0) and (ranges <= 8.0).all() and (ranges >= 0).all()
    base = env.base_env
    last = base.ranges(env.transform[0].angles, 8.0)  # from the true state now
    assert torch.allclose(td["next", "ranges"][:, -1], last)
    assert (ranges < 8.0).any()  # the layouts are seen
    # the first 8 entries are the paper's observation, untouched
    plain = TransformedEnv(ASVEnv(num_envs=6, seed=0, task=TASK), Compose(CaptureObservation()))
    torch.manual_seed(0)
    assert plain.reset()["observation"].shape[-1] == 8


def test_noise_dropout_and_latency():
    torch.manual_seed(0)
    clean, noisy = _stack(64, seed=2), _stack(64, RangeNoise(std=0.1, dropout=0.2, seed=5), seed=2)
    a, b = clean.reset()["ranges"], noisy.reset()["ranges"]
    dropped = (b == 8.0) & (a < 8.0)
    seen = a < 7.5
    assert 0.12 < dropped[seen].float().mean() < 0.28
    kept = seen & ~dropped & (a > 0.5)
    assert 0.07 < (b - a)[kept].std() < 0.13 and abs(float((b - a)[kept].mean())) < 0.02
    with pytest.raises(ValueError, match=r"dropout must be in \[0, 1\)"):
        RangeNoise(dropout=1.0)

    late, now = _stack(3, RangeLatency(0.2), seed=4), _stack(3, seed=4)
    acts = torch.rand(12, 3, 2) * 2 - 1
    seq = []
    for env in (late, now):
        td = env.reset()
        rows = [td["ranges"]]
        for t in range(12):
            td["action"] = acts[t]
            td = env.step(td)["next"]
            rows.append(td["ranges"])
        seq.append(torch.stack(rows))
    # two policy periods late; the first two readings hold the reset's
    assert torch.allclose(seq[0][2:], seq[1][:-2]) and torch.allclose(seq[0][1], seq[1][0])
    with pytest.raises(ValueError, match="multiple of the policy period"):
        _stack(2, RangeLatency(0.15)).reset()


def test_native_auto_reset_equals_torchrls_chain_with_beams():
    outs = []
    for native in (True, False):
        env = _stack(8, RangeNoise(std=0.05, dropout=0.1, seed=1), RangeLatency(0.1), seed=7)
        env.native_autoreset = native
        env.base_env.native_autoreset = native
        g = torch.Generator().manual_seed(3)
        td, rows = env.reset(), []
        for _ in range(60):
            td["action"] = torch.rand(8, 2, generator=g) * 2 - 1
            td, root = env.step_and_maybe_reset(td)
            rows.append(td["next"].select("observation", "ranges", "collision", "reward", "done").clone())
            td = root
        outs.append(torch.stack(rows))
    assert outs[0]["done"].any()  # resets happened
    for k in ("observation", "ranges", "reward", "collision"):
        assert torch.equal(outs[0][k], outs[1][k]), k


def test_a_condition_carries_its_sensor():
    c = Condition("obstacle-sense", task=TASK, ranges=RangeSensorSpec(num_beams=8, fov_deg=180, max_range=6.0,
                                                                      noise_std=0.02, latency_s=0.1))  # fmt: skip
    env = make_env(c, num_envs=2, seed=0)
    names = [type(t).__name__ for t in env.transform]
    assert names[-2:] == ["CaptureObservation", "BeamObservation"] and "RangeLatency" in names
    assert env.reset()["observation"].shape == (2, 16)
    beams = next(t for t in env.transform if isinstance(t, RangeBeams))
    assert beams.angles.tolist() == pytest.approx([-math.pi / 2 + i * math.pi / 7 for i in range(8)], abs=1e-6)
    with pytest.raises(ValueError, match="RangeSensorSpec.fov_deg must be in"):
        RangeSensorSpec(fov_deg=400)
    # a sensor and no sampler: open water, every beam at its maximum
    water = make_env(Condition("no-obstacles", ranges=RangeSensorSpec(max_range=7.0)), num_envs=2, seed=0).reset()
    assert (water["ranges"] == 7.0).all() and (water["observation"][:, 8:] == 1.0).all()
    with pytest.raises(ValueError, match="needs an ASVEnv with obstacle slots"):
        TransformedEnv(ASVEnv(num_envs=1, seed=0), Compose(RangeBeams(4))).reset()


def test_sector_pooling_sees_a_buoy_between_two_beams():
    import torch

    from asvrl.envs import ASVEnv

    # a 0.2 m buoy 4 m out at 5.6 deg: midway between the 0 and 11.25 deg beams of 32 (hand: its edge subtends
    # asin(0.2 / 4) = 2.9 deg, so neither ray meets it); with 4 rays a beam, one of them does
    x, y = 4 * math.cos(math.radians(5.625)), 4 * math.sin(math.radians(5.625))
    out = {}
    for k in (1, 4):
        env = TransformedEnv(ASVEnv(num_envs=1, seed=0, obstacle_slots=(1, 0)),
                             Compose(RangeBeams(32, max_range=8.0, rays_per_beam=k), CaptureObservation(), BeamObservation()))  # fmt: skip
        env.base_env.set_reset_state(pose=torch.zeros(1, 3), discs=torch.tensor([[[x, y, 0.2]]]))
        out[k] = env.reset()["ranges"][0]
    assert (out[1] == 8.0).all()
    hit = out[4][16:18]  # the beams at 0 and 11.25 deg: the buoy straddles both sectors' edge
    assert hit.min() == pytest.approx(3.8, abs=0.05) and (out[4] <= out[1]).all()
    with pytest.raises(ValueError, match="rays_per_beam must be an integer >= 1"):
        RangeBeams(8, rays_per_beam=0)
