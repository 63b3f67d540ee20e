"""Export a trained policy for the boat: ``policy.pt``, the deployment bundle, the ONNX agent model.

    asvrl export runs/ppo/checkpoint.pt --out runs/ppo/export              # policy.pt + bundle/
    asvrl export runs/ppo/checkpoint.pt --out runs/ppo/export --onnx       # + kingfisher_capture.onnx
    asvrl export runs/ppo/policy.pt --out runs/ppo/export --no-bundle --onnx

``policy.pt`` is TorchScript, loadable with plain ``torch.jit.load`` (obs ``[.., 8]`` -> command).
The bundle (``bundle/``: ``controller.pt``, ``perception.pt``, ``arbiter.pt``, ``manifest.yaml``
with the SHA-256 of every file and the timing contract) is what ``asvrl hil`` and the onboard
runtime load; the run's ``config.yaml`` beside the checkpoint is recorded in its manifest.
``--onnx`` writes the model the authors' ROS 2 agent loads (needs ``asvrl[onnx]``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from asvrl.cli._common import add_out


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("policy", help="a training checkpoint.pt or a policy.pt")
    add_out(ap, "runs/export")
    ap.add_argument("--onnx", action="store_true", help="also write kingfisher_capture.onnx (the ROS 2 agent's model)")
    ap.add_argument("--no-bundle", action="store_true", help="only policy.pt (and the ONNX model)")
    ap.add_argument("--camera", help="a calibrated camera YAML for the bundle's perception (default: the authors')")


def run(args: argparse.Namespace, ap: argparse.ArgumentParser) -> Path:
    src = Path(args.policy)
    if not src.is_file():
        ap.error(f"policy not found: {src}")
    if args.onnx:
        import importlib.util

        if importlib.util.find_spec("onnx") is None:
            ap.error("--onnx needs onnx and onnxruntime: pip install 'asvrl[onnx]'")
    from asvrl.deploy import export_bundle, export_controller, export_onnx
    from asvrl.deploy.export import policy_module
    from asvrl.perception import CameraModel
    from asvrl.spec.io import load_yaml

    policy_module(src)  # a policy this command exports, checked before anything is written
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    written = [export_controller(src, out / "policy.pt") and out / "policy.pt"]
    if args.onnx:
        written.append(export_onnx(src, out / "kingfisher_capture.onnx"))
    if not args.no_bundle:
        cfg = src.parent / "config.yaml"
        camera = CameraModel.from_yaml(args.camera) if args.camera else None
        written.append(export_bundle(src, out / "bundle", camera=camera,
                                     training_config=load_yaml(cfg) if cfg.is_file() else None))  # fmt: skip
    for w in written:
        print(f"wrote {w}")
    return out
