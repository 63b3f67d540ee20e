"""The native auto-reset gives torchrl's generic step_and_maybe_reset result, key for key."""

from dataclasses import replace

import pytest
import torch
from torchrl.envs.utils import check_env_specs

from asvrl.envs import ASVEnv, TaskParams
from asvrl.spec.conditions import CONDITIONS, get_condition
from asvrl.spec.obstacles import LayoutSampler
from asvrl.transforms import make_env

# short episodes with near goals and first-approach ends: full, partial and no resets all occur
TASK = TaskParams(episode_length_s=2.5, goal_range=(0.1, 0.8), goal_bearing=(-1.0, 1.0), first_approach=True)


def _rollout(make, fast: bool, steps: int = 60):
    env = make()
    env.native_autoreset = fast
    gen = torch.Generator().manual_seed(1)
    td, out, partial = env.reset(), [], 0
    for _ in range(steps):
        td["action"] = 0.7 + (torch.rand(env.batch_size[0], 2, generator=gen) - 0.5) * 1.2  # forward, turning
        full, td = env.step_and_maybe_reset(td)
        done = full["next", "done"]
        partial += int(done.any() and not done.all())
        out.append((full.clone(), td.clone()))
    return out, partial


def _assert_same(a, b, name):
    for (fa, ra), (fb, rb) in zip(a, b):
        for x, y in ((fa, fb), (ra, rb)):
            assert set(x.keys(True, True)) == set(y.keys(True, True)), name
            for k in x.keys(True, True):
                assert x[k].dtype == y[k].dtype and torch.equal(x[k], y[k]), (name, k)


@pytest.mark.parametrize("name", ["base", *CONDITIONS])
def test_native_autoreset_equals_torchrl_chain(name):
    if name == "base":
        def make():
            return ASVEnv(num_envs=7, seed=3, task=TASK)
    else:
        # a condition with range beams needs obstacles to see: the short task with a layout sampler
        task = TASK if get_condition(name).ranges is None else replace(TASK, obstacles=LayoutSampler(discs=(1, 3), max_discs=3))

        def make():
            return make_env(name, 7, seed=3, task=task)
    fast, partial = _rollout(make, True)
    slow, _ = _rollout(make, False)
    assert partial >= 3  # the masked merge was exercised
    _assert_same(fast, slow, name)


def test_pre_reset_next_observation_is_kept_for_bootstrapping():
    env = ASVEnv(num_envs=4, seed=0, task=TaskParams(episode_length_s=0.3))
    td = env.reset()
    for _ in range(3):
        td["action"] = torch.ones(4, 2)
        full, td = env.step_and_maybe_reset(td)
    assert full["next", "truncated"].all()
    # "next" holds where the boats got to after 3 steps; the next root is a fresh start at the origin
    assert (full["next", "pose"][:, :2].norm(dim=-1) > 0.05).all()
    torch.testing.assert_close(td["pose"][:, :2], torch.zeros(4, 2))
    assert not td["done"].any() and (td["prev_action"] == 0).all()


def test_specs_and_fallback_still_hold():
    env = make_env("train", 3, seed=0)
    check_env_specs(env)
    td = env.reset()
    td["action"] = torch.zeros(3, 2)
    td["next"] = td.select("observation").clone()  # a preset "next": torchrl's chain handles it
    full, nxt = env.step_and_maybe_reset(td)
    assert "observation" in nxt.keys()


def test_integrate_with_the_cg_at_the_origin_is_bit_identical_to_the_coupled_form():
    from asvrl.envs import VesselParams
    from asvrl.envs import dynamics as fd

    g = torch.Generator().manual_seed(0)
    n, v = 2048, VesselParams()
    mass, iz, zero = torch.full((n,), float(v.mass)), torch.full((n,), float(v.izz)), torch.zeros(n)
    dl = torch.tensor(v.planar_linear_damping).expand(n, 3)
    dq = torch.tensor(v.planar_quadratic_damping).expand(n, 3)
    k = fd.planar_coefficients(mass, iz, zero, zero, dl, dq)
    assert not k.coupled and fd.planar_coefficients(mass, iz, zero + 0.01, zero, dl, dq).coupled
    eta, nu, tau = torch.randn(n, 3, generator=g), torch.randn(n, 3, generator=g), 20 * torch.randn(n, 3, generator=g)
    for current in (None, 0.3 * torch.randn(n, 2, generator=g)):
        fast = fd.integrate(eta, nu, tau, k, 0.02, 5, current=current)
        full = fd.integrate(eta, nu, tau, k._replace(coupled=True), 0.02, 5, current=current)
        assert all(torch.equal(a, b) for a, b in zip(fast, full))


def test_compiled_step_matches_the_eager_step():
    eager = make_env("train-current", 64, seed=5)
    compiled = make_env("train-current", 64, seed=5, compile_step=True)
    assert compiled.base_env.compiled and not eager.base_env.compiled
    gen = torch.Generator().manual_seed(0)
    a, b = eager.reset(), compiled.reset()
    for _ in range(15):
        act = torch.rand(64, 2, generator=gen) * 2 - 1
        a["action"], b["action"] = act, act.clone()
        fa, a = eager.step_and_maybe_reset(a)
        fb, b = compiled.step_and_maybe_reset(b)
        for key in ("pose", "velocity", "observation", "reward"):
            torch.testing.assert_close(fb["next", key], fa["next", key], rtol=1e-4, atol=1e-4)
        assert torch.equal(fa["next", "done"], fb["next", "done"])
