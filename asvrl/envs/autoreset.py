"""A native auto-reset for batched torchrl envs whose ``_reset`` honours a ``_reset`` mask.

torchrl's generic :meth:`~torchrl.envs.EnvBase.step_and_maybe_reset` runs a chain of generic
steps around the env's own ``_step`` and ``_reset`` on every call: shape and done-spec checks,
``step_mdp`` (key filtering through the specs), ``any_done``, ``reset`` with its own checks and
the masked merge. :class:`NativeAutoReset` does the same work directly, as Isaac Lab and Brax do
(on a 2-core CPU at N = 4096 the difference is within the machine's noise, see RESULTS.md: there
the resets' own arithmetic dominates): the done rows are reset inside the call, the returned ``"next"`` keeps the pre-reset
observation (for bootstrapping), and the root tensordict of the next step carries the reset
rows' fresh start. The result is the generic one, key for key and value for value (tested).

Anything the fast path does not cover (a preset ``"next"``, partial ``"_step"`` masks, another
device, post-step hooks, a subclass that changed the key layout) falls back to the generic chain.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase

__all__ = ["NativeAutoReset"]


class NativeAutoReset:
    """Mixin for an :class:`~torchrl.envs.EnvBase` (first in the bases): a direct
    ``step_and_maybe_reset``.

    Requirements on the env (``ASVEnv`` and ``TransformedEnv`` stacks of it meet them): one root
    ``done`` group (``done``, ``terminated``, ``truncated`` of shape ``[*batch, 1]``), a ``_reset``
    that resets exactly the rows of a ``"_reset"`` mask, and a ``_step`` that returns every
    observation and done key. Set ``native_autoreset = False`` on an instance to use torchrl's chain.
    """

    native_autoreset: bool = True

    def _autoreset_keys(self) -> tuple[list, list, list, bool]:
        """(keys the next root takes from ``"next"``, done keys, action keys, whether the layout
        suits the fast path), computed once per spec layout."""
        cache = self.__dict__.get("_autoreset_cache")
        if cache is None:
            obs = list(self.observation_spec.keys(True, True))
            state = [k for k in self.full_state_spec.keys(True, True) if k not in obs]
            done = list(self.full_done_spec.keys(True, True))
            layout_ok = tuple(self.reset_keys) == ("_reset",) and "done" in done
            cache = (obs + state + done, done, list(self.action_keys), layout_ok)
            self.__dict__["_autoreset_cache"] = cache
        return cache

    def empty_cache(self):  # torchrl clears its key caches when a transform is added
        self.__dict__.pop("_autoreset_cache", None)
        return super().empty_cache()

    def _autoreset_supported(self, tensordict: TensorDictBase) -> bool:
        if not self.native_autoreset or not self._autoreset_keys()[3] or self._post_step_mdp_hooks is not None:
            return False
        keys = tensordict.keys()
        return ("next" not in keys and "_step" not in keys and tensordict.device == self.device
                and tensordict.batch_size == self.batch_size)  # else torchrl's chain (and its checks)

    def step_and_maybe_reset(self, tensordict: TensorDictBase) -> tuple[TensorDictBase, TensorDictBase]:
        """Steps, then resets the done rows in place of torchrl's generic chain.

        Returns ``(tensordict, next_root)`` as :meth:`EnvBase.step_and_maybe_reset` does:
        ``tensordict`` with the step's ``"next"`` (pre-reset: the final observation of a finished
        episode, its reward and done flags), and the root of the next step (the reset rows' new
        start, done flags cleared there).
        """
        if not self._autoreset_supported(tensordict):
            return super().step_and_maybe_reset(tensordict)
        nxt = self._step(tensordict)
        tensordict.set("next", nxt)
        carry, done_keys, action_keys, _ = self._autoreset_keys()
        root = nxt.select(*carry)
        action_keys = [k for k in action_keys if k in tensordict.keys(True)]
        done = nxt.get("done")
        if bool(done.any()):  # one host sync; free on a CPU, and resets happen nearly every step
            # the reset sees the stepped root, as in torchrl's chain (a transform may keep the other rows' values)
            fresh = self._reset(root.clone(False).set("_reset", done.clone()))
            keep = ~done.reshape(self.batch_size)
            # torchrl's merge: reset rows from the fresh start, others as stepped
            for key in carry:
                old = root.get(key)
                m = keep.reshape(*keep.shape, *([1] * (old.dim() - keep.dim())))
                root.set(key, torch.where(m, old, fresh.get(key)))
            for key in done_keys:
                root.set(key, torch.zeros_like(root.get(key)))
            # the stale action: torchrl's merge zero-pads it in the rows of a partial reset
            partial = not bool(done.all())
            for key in action_keys:
                a = tensordict.get(key)
                if partial:
                    a = torch.where(keep.reshape(*keep.shape, *([1] * (a.dim() - keep.dim()))), a, torch.zeros_like(a))
                root.set(key, a)
        else:
            for key in action_keys:
                root.set(key, tensordict.get(key))
        return tensordict, root
