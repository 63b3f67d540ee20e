"""The torchrl transform checklist, applied to every asvrl transform."""

import torch
from torchrl.envs import Compose, SerialEnv, TransformedEnv
from torchrl.envs.utils import check_env_specs

from asvrl.envs import ASVEnv
from asvrl.transforms import CaptureObservation


def run_checklist(make_transform):
    # single env, batched env, inside Compose, check_env_specs
    for n in (1, 5):
        env = TransformedEnv(ASVEnv(num_envs=n, seed=0), Compose(make_transform(), CaptureObservation()))
        check_env_specs(env)
        td = env.rollout(12, break_when_any_done=False)
        assert td["next", "observation"].shape == (n, 12, 8)
    # bare transform (no Compose)
    env = TransformedEnv(ASVEnv(num_envs=3, seed=0), make_transform())
    check_env_specs(env)
    # inside a SerialEnv
    serial = SerialEnv(2, lambda: TransformedEnv(ASVEnv(num_envs=2, seed=1), Compose(make_transform(), CaptureObservation())))
    check_env_specs(serial)
    serial.close()
    # the rollout's action is what the policy wrote
    env = TransformedEnv(ASVEnv(num_envs=4, seed=0), Compose(make_transform(), CaptureObservation()))
    acts = torch.rand(20, 4, 2) * 2.4 - 1.2
    td = env.reset()
    stored = []
    for a in acts:
        td["action"] = a.clone()
        td, nxt = env.step_and_maybe_reset(td)
        stored.append(td["action"].clone())
        td = nxt
    torch.testing.assert_close(torch.stack(stored), acts, rtol=0, atol=0)
    # observation agrees with the (perturbed) measurements, at reset and every step
    from asvrl.envs.capture import capture_observation

    td = env.reset()
    torch.testing.assert_close(td["observation"], capture_observation(td["pose"], td["velocity"], td["goal"], td["prev_action"]))
    for a in acts[:8]:
        td["action"] = a
        td, nxt = env.step_and_maybe_reset(td)
        n = td["next"]
        torch.testing.assert_close(n["observation"], capture_observation(n["pose"], n["velocity"], n["goal"], n["prev_action"]))
        torch.testing.assert_close(n["prev_action"], a.clamp(-1, 1))
        td = nxt
