"""The policy observation built from the (perturbed) measurement keys."""

from __future__ import annotations

from tensordict import TensorDictBase
from torchrl.envs.transforms import Transform

from asvrl.envs.capture import capture_observation, energy

__all__ = ["CaptureObservation"]


class CaptureObservation(Transform):
    """Rebuilds ``observation`` [.., 8] from ``pose``, ``velocity``, ``goal`` and ``prev_action``.

    Put it last in a stack: its step runs after every sensing transform, so the observation agrees
    with the perturbed measurements, at reset as at every step. It also makes ``prev_action`` the
    policy's own (saturated) previous action, as the authors' env observed it: below it, action
    transforms (rate limit, loss of effectiveness, noise) change what the base env receives.

    For the same reason the energy reward term is re-evaluated here on the policy's saturated
    action, as the authors' env penalises it (the base env only sees the command after the rate
    limit, loss of effectiveness and action noise): ``("reward_terms", "energy")`` is replaced and
    ``reward`` corrected by ``w_energy * (new - old)``.
    """

    def __init__(self):
        super().__init__(
            in_keys=["pose", "velocity", "goal", "prev_action"],
            out_keys=["observation"],
            in_keys_inv=["action"],
            out_keys_inv=["action"],
        )

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        if "action" in tensordict.keys():
            tensordict.set("policy_action", tensordict.get("action").clamp(-1.0, 1.0))
        return tensordict

    def _observe(self, td: TensorDictBase) -> TensorDictBase:
        td.set("observation", capture_observation(td["pose"], td["velocity"], td["goal"], td["prev_action"]))
        return td

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        policy_action = tensordict.get("policy_action", None)
        if policy_action is not None:
            next_tensordict.set("prev_action", policy_action)
            self._policy_energy(policy_action, next_tensordict)
        return self._observe(next_tensordict)

    def _policy_energy(self, action, next_tensordict: TensorDictBase) -> None:
        terms = next_tensordict.get("reward_terms", None)
        task = getattr(getattr(self.parent, "base_env", None), "task", None) if self.parent is not None else None
        if terms is None or task is None:
            return
        w = task.rewards
        new = energy(action, task.control_dt, w.energy_max).unsqueeze(-1)
        next_tensordict.set("reward", next_tensordict.get("reward") + w.energy * (new - terms.get("energy")))
        terms.set("energy", new)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._observe(tensordict_reset)

    def _reset_env_preprocess(self, tensordict):
        return tensordict

    def forward(self, tensordict):
        return self._observe(tensordict)
