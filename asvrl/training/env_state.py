"""Exact snapshots of an env stack for ``--resume``: the base env's state and every transform's
random generator. Only tensors and plain containers, so ``torch.load(weights_only=True)`` reads them.
"""

from __future__ import annotations

from torchrl.envs import EnvBase, TransformedEnv

__all__ = ["env_snapshot", "env_restore"]


def _transforms(env: EnvBase) -> list:
    if not isinstance(env, TransformedEnv):
        return []
    t = env.transform
    return list(t.transforms) if hasattr(t, "transforms") else [t]


def env_snapshot(env: EnvBase) -> dict:
    base = env.base_env if isinstance(env, TransformedEnv) else env
    if not hasattr(base, "state_dict_full"):
        raise TypeError(f"cannot snapshot {type(base).__name__}: it has no state_dict_full()")
    gens = {}
    for i, t in enumerate(_transforms(env)):
        g = getattr(t, "_gen", None)
        if g is not None:
            gens[str(i)] = g.get_state()
    return {"base": base.state_dict_full(), "generators": gens}


def env_restore(env: EnvBase, snap: dict) -> None:
    from asvrl.transforms._common import make_generator

    base = env.base_env if isinstance(env, TransformedEnv) else env
    base.load_state_dict_full(snap["base"])
    ts = _transforms(env)
    for i, state in snap["generators"].items():
        t = ts[int(i)]
        t._gen = make_generator(0, base.device)
        t._gen.set_state(state)
