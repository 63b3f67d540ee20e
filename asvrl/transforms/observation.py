"""The policy observation built from the (perturbed) measurement keys."""

from __future__ import annotations

from tensordict import TensorDictBase
from torchrl.envs.transforms import Transform

from asvrl.envs.capture import capture_observation

__all__ = ["CaptureObservation"]


class CaptureObservation(Transform):
    """Rebuilds ``observation`` [.., 8] from ``pose``, ``velocity``, ``goal`` and ``prev_action``.

    Put it last in a stack: its step runs after every sensing transform, so the observation agrees
    with the perturbed measurements, at reset as at every step. It also makes ``prev_action`` the
    policy's own (saturated) previous action, as the authors' env observed it: below it, action
    transforms (rate limit, loss of effectiveness, noise) change what the base env receives.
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
        return self._observe(next_tensordict)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._observe(tensordict_reset)

    def _reset_env_preprocess(self, tensordict):
        return tensordict

    def forward(self, tensordict):
        return self._observe(tensordict)
