"""The authors' training code as it ran (issue 25's reproduction switches): each switch against a
hand-computed or closed-form expectation, and never part of a default."""

import math

import pytest
import torch
from torchrl.envs import Compose, TransformedEnv

from asvrl.envs import ASVEnv
from asvrl.spec import CONDITIONS, NO_RATE_LIMIT, AuthorsCodeQuirks, Condition, TaskParams, get_condition
from asvrl.transforms import CaptureObservation, make_env
from asvrl.transforms.quirks import ActionRescale, CogRandomWalk, LegacyThrustLookup

#: the bollard-pull table's last entry [N] (../shared/reference/kingfisher.md)
FULL_FORWARD_N = 19.5


def _env(n, *ts, seed=0):
    return TransformedEnv(ASVEnv(num_envs=n, seed=seed), Compose(*ts, CaptureObservation()))


def test_legacy_lookup_reads_full_reverse_as_full_forward():
    # two boats from rest, same heading: one sends -1 through the old lookup, one sends +1 without it
    old, ref = _env(1, LegacyThrustLookup(), seed=4), _env(1, seed=4)
    td_o, td_r = old.reset(), ref.reset()
    for _ in range(20):
        td_o = old.step(td_o.update({"action": torch.tensor([[-1.0, -1.0]])}))["next"]
        td_r = ref.step(td_r.update({"action": torch.tensor([[1.0, 1.0]])}))["next"]
    torch.testing.assert_close(old.base_env._nu, ref.base_env._nu)
    # forward speed after 2 s at 2 x 19.5 N on 35 kg with the surge drag: clearly forward
    assert old.base_env._nu[0, 0] > 1.0


def test_legacy_lookup_leaves_other_commands_alone():
    t = LegacyThrustLookup()
    from tensordict import TensorDict

    a = torch.tensor([[-1.0, -0.9995], [-0.998, 0.3], [1.0, -0.5]])
    out = t._inv_call(TensorDict({"action": a.clone()}, batch_size=[3]))["action"]
    expected = torch.tensor([[1.0, 1.0], [-0.998, 0.3], [1.0, -0.5]])
    torch.testing.assert_close(out, expected)


def test_action_rescale_scales_match_the_closed_form():
    n = 20000
    env = _env(n, ActionRescale((0.85, 1.0), seed=3))
    td = env.reset()
    td = env.step(td.update({"action": torch.ones(n, 2)}))["next"]
    s = env.transform[0]._state
    assert s.min() >= 0.85 - 1e-6 and s.max() <= 1.0
    # m ~ U[0.85, 1], s ~ U[m, 1]: E[s] = (1 + E[m]) / 2 = 0.9625; P(s < 0.9) = E[(0.9 - m)+ / (1 - m)]
    assert abs(s.mean().item() - 0.9625) < 0.002
    m = torch.linspace(0.85, 1.0, 100001)[:-1]
    p_low = ((0.9 - m).clamp_min(0) / (1 - m)).mean().item()
    assert abs((s < 0.9).float().mean().item() - p_low) < 0.01
    # the command the env got is s * 1 (no clipping needed), the policy's action untouched
    torch.testing.assert_close(env.base_env._prev_action, s)
    # one factor per thruster, both drawn in [m, 1] given the same m: they differ, and given m
    # they are independent (the left and right factors correlate only through m)
    assert (s[:, 0] != s[:, 1]).float().mean() > 0.99
    c = torch.corrcoef(s.T)[0, 1].item()
    # closed form: Var(s) = E[(1-m)^2]/12 + Var((1+m)/2), Cov(sL, sR) = Var((1+m)/2) = 0.15^2 / 48
    var_m = 0.15**2 / 12
    e_w2 = ((1 - m) ** 2).mean().item()
    want = (var_m / 4) / (e_w2 / 12 + var_m / 4)
    assert abs(c - want) < 0.03


def test_action_rescale_redraws_only_reset_rows_and_clips():
    env = _env(4, ActionRescale((0.85, 1.0), seed=5))
    td = env.reset()
    before = env.transform[0]._state.clone()
    td = env.step(td.update({"action": torch.full((4, 2), -3.0)}))["next"]
    assert (env.base_env._prev_action >= -1.0).all()
    td["_reset"] = torch.tensor([[True], [False], [False], [False]])
    env.reset(td)
    after = env.transform[0]._state
    torch.testing.assert_close(after[1:], before[1:])
    assert not torch.equal(after[0], before[0])


def test_cog_random_walk_accumulates_over_resets():
    n, k = 4000, 9
    env = _env(n, CogRandomWalk((-0.05, 0.05), seed=1))
    env.reset()
    assert env.base_env.params["cog"][:, 1].abs().max() <= 0.05 + 1e-7
    for _ in range(k - 1):
        env.reset()
    cog = env.base_env.params["cog"][:, 1]
    # the sum of k uniforms on [-0.05, 0.05]: std sqrt(k) * 0.1 / sqrt(12) = 0.0866 for k = 9
    assert abs(cog.std().item() - math.sqrt(k) * 0.1 / math.sqrt(12)) < 0.004
    assert cog.abs().max() > 0.05  # beyond any single draw: a walk, not a redraw


def test_as_ran_conditions_and_spawn_heading():
    env = make_env("train-authors-norate-asran", num_envs=2000, seed=0)
    env.reset()
    psi = env.base_env._eta[:, 2]
    assert psi.min() >= 0.0 and psi.max() < math.pi and psi.max() > 3.0
    q = get_condition("train-authors-norate-asran").quirks
    assert q == AuthorsCodeQuirks(cog_random_walk=(-0.05, 0.05), legacy_thrust_lookup=True, action_rescale=(0.85, 1.0))
    assert get_condition("train-authors-asran").rate_limit == 1.0
    names = [type(t).__name__ for t in env.transform]
    assert names[:2] == ["LegacyThrustLookup", "CogRandomWalk"] and names[-2] == "ActionRescale"
    # the default spawn heading stays the paper's
    assert TaskParams().spawn_heading == (-math.pi, math.pi)


def test_no_default_condition_carries_quirks():
    assert [k for k, c in CONDITIONS.items() if c.quirks is not None] == ["train-authors-asran",
                                                                          "train-authors-norate-asran"]


def test_quirks_are_training_only_and_round_trip():
    from asvrl.envs.twin.setup import twin_setup
    from asvrl.gym_envs.scalar import scalar_supported

    c = Condition("q", policy=NO_RATE_LIMIT, rate_limit=None, quirks=AuthorsCodeQuirks(legacy_thrust_lookup=True))
    with pytest.raises(ValueError, match="quirks"):
        twin_setup(c)
    assert not scalar_supported(c)
    back = Condition.from_yaml(get_condition("train-authors-norate-asran").to_yaml())
    assert back == get_condition("train-authors-norate-asran")
    with pytest.raises(ValueError, match="action_rescale"):
        AuthorsCodeQuirks(action_rescale=(0.9, 1.2))
    with pytest.raises(ValueError, match="spawn_heading"):
        TaskParams(spawn_heading=(1.0, float("nan")))
