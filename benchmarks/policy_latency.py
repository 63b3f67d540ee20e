"""Single-observation latency of the deployed TorchScript policy, one thread.

Target (the project's performance notes): <= 15 us (the paper: ~50 us on a Jetson Xavier CPU). Baselines in
the same run: the eager plain-torch network, and the TensorDict actor used in training.

    python benchmarks/policy_latency.py [--iters 20000]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import torch
from tensordict import TensorDict

from asvrl.deploy import export_controller
from asvrl.training import make_actor_critic


def per_call_us(fn, x, iters: int) -> float:
    for _ in range(500):
        fn(x)
    best = float("inf")
    for _ in range(5):  # best of 5 blocks: the machine is noisy
        t = time.perf_counter()
        for _ in range(iters // 5):
            fn(x)
        best = min(best, (time.perf_counter() - t) / (iters // 5) * 1e6)
    return best


def measure(iters: int = 20000) -> dict[str, float]:
    """Per-call microseconds, one thread: ``policy.pt``, the bare scripted MLP (the floor), the eager
    network and the TensorDict actor."""
    torch.set_num_threads(1)
    actor, _, policy_module, _, _ = make_actor_critic()
    with tempfile.TemporaryDirectory() as d:
        export_controller(actor, Path(d) / "policy.pt")
        loaded = torch.jit.load(str(Path(d) / "policy.pt"))
    obs = torch.randn(1, 8)
    with torch.no_grad():
        ts = per_call_us(loaded, obs, iters)
        eager = per_call_us(lambda o: actor.net(o).clamp(-1, 1), obs, iters)
        bare = per_call_us(torch.jit.script(actor.net), obs, iters)
        td = TensorDict({"observation": obs}, batch_size=[1])
        tdm = per_call_us(lambda t: policy_module(t.clone(False)), td, max(2000, iters // 10))
    return {"torchscript_us": ts, "bare_us": bare, "eager_us": eager, "tensordict_us": tdm}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--iters", type=int, default=20000)
    args = ap.parse_args()
    m = measure(args.iters)
    ts, bare, eager, tdm = m["torchscript_us"], m["bare_us"], m["eager_us"], m["tensordict_us"]
    print(f"TorchScript policy.pt : {ts:7.1f} us per observation (target <= 15 us)")
    print(f"bare scripted MLP     : {bare:7.1f} us  (the floor of this machine; policy.pt = {ts / bare:.2f} x it)")
    print(f"eager nn.Sequential   : {eager:7.1f} us  ({eager / ts:.1f} x TorchScript)")
    print(f"TensorDict actor      : {tdm:7.1f} us  ({tdm / ts:.1f} x TorchScript)")

if __name__ == "__main__":
    main()
