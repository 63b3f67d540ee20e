"""``check_transform``: the checklist every asvrl transform passes, for your own transform too.

Usage in a pytest file::

    from asvrl.testing import check_transform

    def test_my_transform():
        check_transform(lambda: MyTransform(gain=0.5))

Each item raises ``AssertionError`` naming the item that failed (or lets the transform's own
exception through, with the item in its notes).
"""

from __future__ import annotations

from collections.abc import Callable

import torch
from torchrl.envs import Compose, SerialEnv, TransformedEnv
from torchrl.envs.transforms import Transform
from torchrl.envs.utils import check_env_specs

from asvrl.envs import ASVEnv, TaskParams
from asvrl.envs.capture import capture_observation

__all__ = ["check_transform", "CHECKS"]

#: the checklist items, in the order they run
CHECKS = (
    "single env, Compose, check_env_specs",
    "batched env, Compose, check_env_specs",
    "bare transform (no Compose)",
    "inside a SerialEnv",
    "native auto-reset equals torchrl's chain",
    "the policy's action is untouched",
    "observation consistent with the measurements",
    "partial resets",
)


def _stack(make_transform, n: int, seed: int = 0, task: TaskParams | None = None):
    from asvrl.transforms import AutoResetTransformedEnv, CaptureObservation

    return AutoResetTransformedEnv(ASVEnv(num_envs=n, seed=seed, task=task), Compose(make_transform(), CaptureObservation()))


class _Item:
    def __init__(self, name: str):
        self.name = name

    def __enter__(self):
        return self

    def __exit__(self, kind, exc, tb):
        if exc is None:
            return False
        if isinstance(exc, AssertionError):
            raise AssertionError(f"check_transform [{self.name}]: {exc}") from exc
        exc.add_note(f"check_transform [{self.name}]")
        return False


def _specs(make_transform, n: int, steps: int) -> None:
    env = _stack(make_transform, n)
    check_env_specs(env)
    td = env.rollout(steps, break_when_any_done=False)
    shape = tuple(td["next", "observation"].shape)
    assert shape == (n, steps, 8), f"observation shape {shape}"


def _serial(make_transform) -> None:
    serial = SerialEnv(2, lambda: _stack(make_transform, 2, seed=1))
    try:
        check_env_specs(serial)
    finally:
        serial.close()


def _native_equals_generic(make_transform, gen: torch.Generator) -> None:
    # short episodes with near goals ahead and first-approach ends: full, partial and no resets
    task = TaskParams(episode_length_s=2.5, goal_range=(0.1, 0.8), goal_bearing=(-1.0, 1.0), first_approach=True)
    acts = [0.7 + (torch.rand(6, 2, generator=gen) - 0.5) * 1.2 for _ in range(40)]  # forward, turning
    runs = []
    for native in (True, False):
        env = _stack(make_transform, 6, seed=2, task=task)
        env.native_autoreset = native
        td, out = env.reset(), []
        for a in acts:
            td["action"] = a.clone()
            full, td = env.step_and_maybe_reset(td)
            out.append((full.clone(), td.clone()))
        runs.append(out)
    for i, ((fa, ra), (fb, rb)) in enumerate(zip(*runs)):
        for x, y, what in ((fa, fb, "step"), (ra, rb, "next root")):
            ka, kb = set(x.keys(True, True)), set(y.keys(True, True))
            assert ka == kb, f"step {i}, {what}: keys differ: {sorted(map(str, ka ^ kb))}"
            for k in ka:
                assert torch.equal(x[k], y[k]), f"step {i}, {what}: {k!r} differs"


def _action_untouched(env, wild: torch.Tensor) -> None:
    td, stored = env.reset(), []
    for a in wild:
        td["action"] = a.clone()
        td, nxt = env.step_and_maybe_reset(td)
        stored.append(td["action"].clone())
        td = nxt
    assert torch.equal(torch.stack(stored), wild), "the stored action differs from what the policy wrote"


def _consistent(t, when: str) -> None:
    want = capture_observation(t["pose"], t["velocity"], t["goal"], t["prev_action"])
    assert torch.allclose(t["observation"], want, atol=1e-6), f"{when}: observation != f(measurements)"


def _observation_consistent(env, wild: torch.Tensor) -> None:
    td = env.reset()
    _consistent(td, "at reset")
    for i, a in enumerate(wild[:8]):
        td["action"] = a
        td, nxt = env.step_and_maybe_reset(td)
        _consistent(td["next"], f"step {i}")
        assert torch.equal(td["next", "prev_action"], a.clamp(-1, 1)), f"step {i}: prev_action is not the policy's action"
        td = nxt


def _partial_reset(make_transform, wild: torch.Tensor) -> None:
    env = _stack(make_transform, 4, seed=3)
    td = env.reset()
    keep = torch.tensor([True, False, True, False])
    for a in wild[:5]:
        td["action"] = a.clone()
        _, td = env.step_and_maybe_reset(td)
    before = td.clone()
    td["_reset"] = (~keep).unsqueeze(-1)
    after = env.reset(td.clone())
    for k in before.keys(True, True):
        if k in after.keys(True, True):
            assert torch.equal(after[k][keep], before[k][keep]), f"{k!r} of a row not reset changed"
    _consistent(after, "reset rows")
    assert not after["done"].any(), "a reset row is still done"
    for a in wild[5:10]:  # and the stack steps on from the mixed state
        after["action"] = a.clone()
        _, after = env.step_and_maybe_reset(after)


def check_transform(make_transform: Callable[[], Transform], steps: int = 12) -> None:
    """Runs the transform checklist on fresh instances from ``make_transform()``.

    The stack is ``ASVEnv`` -> the transform -> :class:`~asvrl.transforms.CaptureObservation`
    (the policy input is rebuilt from the measurements, as every asvrl stack does). Items
    (:data:`CHECKS`): specs and rollouts with 1 and 5 envs; the bare transform; a ``SerialEnv``
    of two stacks; the native auto-reset of ``step_and_maybe_reset`` gives torchrl's generic
    result key for key; the ``action`` the policy wrote is what the rollout stores (no in-place
    change leaks); ``observation`` equals the observation of the (perturbed) measurement keys
    and its previous-action slot is the policy's saturated action, at reset and every step;
    a partial reset leaves every entry of the rows not reset as it was, gives the reset rows a
    consistent observation, and the stack steps on from the mixed state.
    """
    gen = torch.Generator().manual_seed(0)
    with _Item(CHECKS[0]):
        _specs(make_transform, 1, steps)
    with _Item(CHECKS[1]):
        _specs(make_transform, 5, steps)
    with _Item(CHECKS[2]):
        check_env_specs(TransformedEnv(ASVEnv(num_envs=3, seed=0), make_transform()))
    with _Item(CHECKS[3]):
        _serial(make_transform)
    with _Item(CHECKS[4]):
        _native_equals_generic(make_transform, gen)
    env = _stack(make_transform, 4)
    wild = torch.rand(20, 4, 2, generator=gen) * 2.4 - 1.2
    with _Item(CHECKS[5]):
        _action_untouched(env, wild)
    with _Item(CHECKS[6]):
        _observation_consistent(env, wild)
    with _Item(CHECKS[7]):
        _partial_reset(make_transform, wild)
