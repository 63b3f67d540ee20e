"""Stage 1 with obstacles: collisions of the hull footprint end the episode with the penalty, layouts
come from the sampler or the reset entries, and the obstacle-free env is unchanged."""

import math

import pytest
import torch

from asvrl.envs import ASVEnv
from asvrl.spec import RewardWeights, TaskParams
from asvrl.spec.obstacles import FAR, LAYOUTS, LayoutSampler

# the Kingfisher's footprint (reference/kingfisher.md): 1.35 m long, 0.98 m beam
HALF_LENGTH, HALF_BEAM = 1.35 / 2, 0.98 / 2


def _wall_ahead(n, x):
    """One wall across the bow at x [m] (heading 0), no discs."""
    segs = torch.tensor([[x, -5.0, x, 5.0]]).expand(n, 1, 4).clone()
    discs = torch.zeros(n, 1, 3)
    discs[..., :2] = FAR
    return discs, segs


def _straight_start(env, n, goal=(8.0, 0.0)):
    env.set_reset_state(pose=torch.zeros(n, 3), goal=torch.tensor([goal]).expand(n, 2))


def test_driving_into_a_wall_is_a_collision_with_its_penalty_and_no_success():
    n = 3
    task = TaskParams(rewards=RewardWeights(collision=-25.0, proximity=-1.0, proximity_margin=0.5))
    env = ASVEnv(num_envs=n, seed=0, task=task, obstacle_slots=(1, 1))
    discs, segs = _wall_ahead(n, 3.0)
    env.set_reset_state(pose=torch.zeros(n, 3), goal=torch.tensor([[3.2, 0.0]] * n), discs=discs, segments=segs)
    td = env.reset()
    # hand-computed: the bow is 0.675 m ahead of the origin, so the clearance at the start is 3 - 0.675
    assert td["clearance"][:, 0].tolist() == pytest.approx([3.0 - HALF_LENGTH] * n, abs=1e-6)
    hit_step, last = None, None
    for k in range(200):
        td["action"] = torch.ones(n, 2)
        out = env.step(td)["next"]
        if out["done"].any():
            hit_step, last = k, out
            break
        prox = out["reward_terms", "proximity"][:, 0]
        want = (1 - out["clearance"][:, 0] / 0.5).clamp_min(0)
        assert torch.allclose(prox, want)
        td = out
    assert hit_step is not None and last["collision"].all() and last["terminated"].all() and not last["truncated"].any()
    assert (last["clearance"] <= 0).all()
    # the hull reached the wall: its origin is at most half a length before it (the boat pitches nothing in stage 1)
    assert (env.state()["eta"][:, 0] >= 3.0 - HALF_LENGTH - 1e-4).all()
    terms = last["reward_terms"]
    assert terms["collision"].eq(1).all() and terms["success"].eq(0).all()
    w = task.rewards
    want = sum(getattr(w, k) * terms[k] for k in terms.keys())
    assert torch.allclose(last["reward"], want, atol=1e-5)


def test_open_water_env_is_unchanged_and_an_empty_layout_changes_nothing():
    plain = ASVEnv(num_envs=4, seed=3)
    assert "clearance" not in plain.reset().keys() and "collision" not in plain.reward_term_names
    torch.manual_seed(0)
    acts = torch.rand(40, 4, 2) * 2 - 1
    outs = []
    # slots but no sampler and no layout: open water, step for step the paper's env
    for env in (ASVEnv(num_envs=4, seed=3), ASVEnv(num_envs=4, seed=3, obstacle_slots=(4, 2))):
        td, rows = env.reset(), []
        for t in range(40):
            td["action"] = acts[t]
            td = env.step(td)["next"]
            rows.append(td.select("observation", "reward", "done"))
        outs.append(torch.stack(rows))
    assert torch.equal(outs[0]["observation"], outs[1]["observation"]) and torch.equal(outs[0]["reward"], outs[1]["reward"])


def test_the_sampler_draws_a_layout_every_episode_and_a_start_inside_is_refused():
    env = ASVEnv(num_envs=64, seed=1, task=TaskParams(obstacles=LayoutSampler(wall_probability=1.0, discs=(2, 4), max_discs=4)))
    assert env.obstacle_slots == (4, 1)
    td = env.reset()
    discs, segs = env.obstacles()
    assert (segs[:, 0, 0] < FAR / 2).float().mean() > 0.9  # nearly every env has its quay
    assert ((discs[..., 2] > 0).sum(1) >= 2).all()
    assert (td["clearance"] > 0).all()
    again = ASVEnv(num_envs=64, seed=1, task=env.task)
    again.reset()
    assert torch.equal(again.obstacles()[0], discs)  # seeded
    # a partial reset redraws only its rows
    mask = torch.zeros(64, dtype=torch.bool)
    mask[:5] = True
    env.reset(td.set("_reset", mask.unsqueeze(-1)))
    d2, _ = env.obstacles()
    assert torch.equal(d2[5:], discs[5:]) and not torch.equal(d2[:5], discs[:5])

    box = ASVEnv(num_envs=2, seed=0, obstacle_slots=(1, 0))
    inside = torch.tensor([[[0.3, 0.0, 0.5]], [[20.0, 0.0, 0.5]]])
    box.set_reset_state(discs=inside)
    with pytest.raises(ValueError, match=r"the start of env\(s\) \[0\] is inside an obstacle"):
        box.reset()
    box.set_reset_state(discs=torch.tensor([[[0.0, 5.0, -1.0]]] * 2))
    with pytest.raises(ValueError, match="negative radius"):
        box.reset()
    with pytest.raises(ValueError, match=r"reset entry \('obstacles', 'discs'\) has shape"):
        box.set_reset_state(discs=torch.zeros(2, 3, 3))
        box.reset()
    with pytest.raises(ValueError, match="obstacle_slots must be two integers"):
        ASVEnv(num_envs=1, obstacle_slots=(1,))
    with pytest.raises(ValueError, match="hold fewer than task.obstacles draws"):
        ASVEnv(num_envs=1, task=TaskParams(obstacles=LayoutSampler()), obstacle_slots=(2, 1))


def test_a_named_layout_as_reset_entries_and_its_ranges():
    lay = LAYOUTS["canal"]
    discs, segs = (torch.tensor(a, dtype=torch.float32) for a in lay.padded(4, 4))
    env = ASVEnv(num_envs=2, seed=0, obstacle_slots=(4, 4))
    env.set_reset_state(pose=torch.tensor([[0.0, 0.0, 0.0], [0.0, 0.0, math.pi / 2]]), goal=torch.tensor([[6.0, 0.0]] * 2),
                        discs=discs.expand(2, 4, 3), segments=segs.expand(2, 4, 4))  # fmt: skip
    env.reset()
    r = env.ranges(torch.tensor([0.0, math.pi / 2, -math.pi / 2]), 10.0)
    # hand-computed: the canal's walls at y = +-5.5; heading 0 sees open water ahead, heading 90 deg the wall at 5.5
    assert r[0].tolist() == pytest.approx([10.0, 5.5, 5.5])
    assert r[1].tolist() == pytest.approx([5.5, 10.0, 10.0])
    assert env.clearance().tolist() == pytest.approx([5.5 - HALF_BEAM, 5.5 - HALF_LENGTH])


def test_net_capture_succeeds_with_the_bottle_between_the_hulls():
    # the net opening (reference: hulls 0.98 m apart outside, 0.127 m pontoons): a bottle 0.3 m ahead and 0.2 m
    # to the side is between the hulls, 0.36 m from the origin: a capture by net, not by the paper's 0.1 m
    goal = torch.tensor([[0.3, 0.2], [0.3, 0.45]])
    out = {}
    for capture in ("distance", "net"):
        env = ASVEnv(num_envs=2, seed=0, task=TaskParams(capture=capture))
        env.set_reset_state(pose=torch.zeros(2, 3), goal=goal)
        td = env.reset()
        td["action"] = torch.zeros(2, 2)
        out[capture] = env.step(td)["next"]
    assert out["distance"]["terminated"].sum() == 0
    assert out["net"]["terminated"][:, 0].tolist() == [True, False]  # 0.45 m aside: outside the 0.30 m half-width
    assert out["net"]["reward_terms", "success"][:, 0].tolist() == [1.0, 0.0]
    with pytest.raises(ValueError, match="capture must be 'distance' or 'net'"):
        TaskParams(capture="grab")
