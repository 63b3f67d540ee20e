"""The ONNX model of the authors' ROS 2 agent contract, run with onnxruntime against policy.pt."""

import subprocess
import sys

import numpy as np
import onnx
import onnxruntime as ort
import pytest
import torch

from asvrl.checkpoint import save_checkpoint
from asvrl.deploy import export_controller, export_onnx
from asvrl.training import GaussianActor


def _session(path):
    return ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])


def _observations(n: int, seed: int) -> np.ndarray:
    """Random observations over (and beyond) the ranges the boat sees; d up to 14 m (clipped at 9)."""
    rng = np.random.default_rng(seed)
    obs = np.concatenate([rng.uniform(-1, 1, (n, 2)), rng.normal(0, 0.5, (n, 3)), np.zeros((n, 3))], 1)
    beta = rng.uniform(-np.pi, np.pi, n)
    obs[:, 5], obs[:, 6], obs[:, 7] = np.cos(beta), np.sin(beta), rng.uniform(0, 14, n)
    return obs.astype(np.float32)


@pytest.mark.parametrize("source", ["actor", "policy.pt", "checkpoint"])
def test_the_onnx_model_matches_policy_pt_on_10000_observations(tmp_path, source):
    torch.manual_seed(3)
    actor = GaussianActor()
    policy = export_controller(actor, tmp_path / "policy.pt")
    save_checkpoint({"actor": actor.state_dict(), "actor_spec": actor.spec}, tmp_path / "checkpoint.pt")
    given = {"actor": actor, "policy.pt": tmp_path / "policy.pt", "checkpoint": tmp_path / "checkpoint.pt"}[source]
    path = export_onnx(given, tmp_path / "agent.onnx")
    model = onnx.load(str(path))
    onnx.checker.check_model(model, full_check=True)
    sess = _session(path)
    (inp,) = sess.get_inputs()
    assert inp.name == "obs" and inp.shape == [1, 8] and inp.type == "tensor(float)"
    assert sess.get_outputs()[0].shape == [1, 2]
    obs = _observations(10_000, 4)
    got = np.concatenate([sess.run(None, {"obs": o[None]})[0] for o in obs])  # one at a time, as the agent runs it
    want = policy(torch.from_numpy(obs)).detach().numpy()
    assert np.abs(got - want).max() <= 1e-5
    assert np.abs(got).max() <= 1.0  # clamped like the agent's own clip
    # beyond 9 m the command no longer depends on d, as in policy.pt and the agent's 9 m cap
    far = obs[:1].copy()
    far[0, 7], farther = 9.0, far.copy()
    farther[0, 7] = 30.0
    np.testing.assert_array_equal(sess.run(None, {"obs": far})[0], sess.run(None, {"obs": farther})[0])


def test_a_non_finite_observation_gives_the_zero_command(tmp_path):
    torch.manual_seed(5)
    path = export_onnx(GaussianActor(), tmp_path / "agent.onnx")
    sess = _session(path)
    for bad in (np.nan, np.inf, -np.inf):
        o = _observations(1, 6)
        o[0, 3] = bad
        np.testing.assert_array_equal(sess.run(None, {"obs": o})[0], np.zeros((1, 2), np.float32))


def test_the_model_runs_with_onnxruntime_alone(tmp_path):
    torch.manual_seed(7)
    actor = GaussianActor()
    policy = export_controller(actor, tmp_path / "policy.pt")
    export_onnx(tmp_path / "policy.pt", tmp_path / "agent.onnx")
    obs = _observations(3, 8)
    np.save(tmp_path / "obs.npy", obs)
    code = ("import sys, numpy as np, onnxruntime as ort\n"
            "s = ort.InferenceSession(sys.argv[1], providers=['CPUExecutionProvider'])\n"
            "o = np.load(sys.argv[2])\n"
            "print(','.join(repr(float(x)) for r in o for x in s.run(None, {'obs': r[None]})[0].ravel()))\n"
            "assert 'torch' not in sys.modules and 'asvrl' not in sys.modules\n")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path / "agent.onnx"), str(tmp_path / "obs.npy")],
                         capture_output=True, text=True, check=True)  # fmt: skip
    got = np.array([float(x) for x in out.stdout.strip().split(",")]).reshape(3, 2)
    np.testing.assert_allclose(got, policy(torch.from_numpy(obs)).detach().numpy(), atol=1e-5, rtol=0)


def test_what_cannot_be_exported_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="policy not found"):
        export_onnx(tmp_path / "missing.pt", tmp_path / "a.onnx")
    with pytest.raises(TypeError, match="cannot export a int"):
        export_onnx(42, tmp_path / "a.onnx")
    wide = torch.nn.Sequential(torch.nn.Linear(8, 3))  # three outputs: not the agent's (left, right)
    with pytest.raises(ValueError, match=r"first output is not \[1, 2\]"):
        export_onnx(wide, tmp_path / "a.onnx")
    assert not (tmp_path / "a.onnx").exists() and not (tmp_path / "a.onnx.tmp").exists()


def test_a_bundle_carries_the_onnx_policy_checksummed(tmp_path):
    from asvrl.deploy import BundleError, export_bundle, load_bundle

    torch.manual_seed(9)
    actor = GaussianActor()
    out = export_bundle(actor, tmp_path / "b", onnx=True)
    mods, manifest = load_bundle(out)
    assert "policy.onnx" in manifest["files"]
    obs = _observations(50, 10)
    sess = _session(out / "policy.onnx")
    got = np.concatenate([sess.run(None, {"obs": o[None]})[0] for o in obs])
    want = export_controller(actor, tmp_path / "policy.pt")(torch.from_numpy(obs)).detach().numpy()
    assert np.abs(got - want).max() <= 1e-5
    raw = bytearray((out / "policy.onnx").read_bytes())
    raw[-1] ^= 1
    (out / "policy.onnx").write_bytes(bytes(raw))
    with pytest.raises(BundleError, match="policy.onnx: missing or its SHA-256"):
        load_bundle(out)
    assert "policy.onnx" not in load_bundle(export_bundle(actor, tmp_path / "plain"))[1]["files"]


def test_an_observation_the_network_overflows_on_gives_the_zero_command_in_both_exports(tmp_path):
    """u, v, r = +-3e38 are finite float32, but the first layer overflows to inf and the next to
    inf - inf = NaN: both exports answer the zero command, as for a NaN observation."""
    torch.manual_seed(11)
    actor = GaussianActor()
    with torch.no_grad():  # large weights, as a trained policy has: 3e38 overflows to inf in the first layer
        for m in actor.net:
            if isinstance(m, torch.nn.Linear):
                m.weight.mul_(30.0)
    policy = export_controller(actor, tmp_path / "policy.pt")
    sess = _session(export_onnx(tmp_path / "policy.pt", tmp_path / "agent.onnx"))
    sess_actor = _session(export_onnx(actor, tmp_path / "actor.onnx"))
    overflowed = 0
    for sign in (1.0, -1.0):
        o = _observations(2, 12)
        o[0, 2:5] = sign * 3e38
        with torch.no_grad():
            raw = actor.mean_network()(torch.from_numpy(o))[0]  # the bare network, as exported before
        overflowed += int(not torch.isfinite(raw).all())
        for got in (policy(torch.from_numpy(o)).numpy(), sess.run(None, {"obs": o[:1]})[0], sess_actor.run(None, {"obs": o[:1]})[0]):
            assert np.isfinite(got).all()
            if not torch.isfinite(raw).all():
                np.testing.assert_array_equal(got[0], [0.0, 0.0])
            else:
                np.testing.assert_allclose(got[0], raw.clamp(-1, 1).numpy(), atol=1e-6)
        assert np.abs(policy(torch.from_numpy(o)).numpy()[1]).sum() > 0  # the other row still drives
    assert overflowed == 2  # the case this test is about happened


def test_a_checkpoint_with_one_nan_weight_is_refused_naming_the_tensor(tmp_path):
    actor = GaussianActor()
    with torch.no_grad():
        actor.net[2].weight[3, 1] = float("nan")
    save_checkpoint({"actor": actor.state_dict(), "actor_spec": actor.spec}, tmp_path / "checkpoint.pt")
    for export in (lambda: export_controller(tmp_path / "checkpoint.pt", tmp_path / "policy.pt"),
                   lambda: export_onnx(tmp_path / "checkpoint.pt", tmp_path / "agent.onnx"),
                   lambda: export_onnx(actor, tmp_path / "agent.onnx")):  # fmt: skip
        with pytest.raises(ValueError, match=r"2\.weight holds 1 non-finite"):
            export()
    assert not (tmp_path / "policy.pt").exists() and not (tmp_path / "agent.onnx").exists()


def test_the_onnx_output_is_clamped_to_the_command_range_as_policy_pt(tmp_path):
    torch.manual_seed(13)
    actor = GaussianActor()
    with torch.no_grad():
        actor.net[-1].weight.mul_(40.0)  # raw outputs far outside [-1, 1]
    obs = _observations(500, 14)
    with torch.no_grad():
        raw = actor.mean_network()(torch.from_numpy(obs)).numpy()
    assert (np.abs(raw) > 1.0).mean() > 0.3
    sess = _session(export_onnx(actor, tmp_path / "agent.onnx"))
    got = np.concatenate([sess.run(None, {"obs": o[None]})[0] for o in obs])
    np.testing.assert_allclose(got, np.clip(raw, -1.0, 1.0), atol=1e-5)


def test_a_policy_with_range_beams_exports_its_wider_input(tmp_path):
    import onnxruntime as ort

    from asvrl.deploy import export_onnx
    from asvrl.deploy.export import DeployedPolicy

    torch.manual_seed(1)
    net = torch.nn.Sequential(torch.nn.Linear(12, 16), torch.nn.ELU(), torch.nn.Linear(16, 2))  # 8 + 4 beams
    torch.jit.script(DeployedPolicy(net, obs_dim=12)).save(str(tmp_path / "policy.pt"))
    path = export_onnx(tmp_path / "policy.pt", tmp_path / "beams.onnx")
    sess = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    assert sess.get_inputs()[0].shape == [1, 12]
    x = np.random.default_rng(3).uniform(-1, 1, (1, 12)).astype(np.float32)
    x[0, 7] = 12.0  # beyond the 9 m clip of the distance input, as the boat's policy sees it
    want = net(torch.from_numpy(np.minimum(x, [[np.inf] * 7 + [9.0] + [np.inf] * 4]).astype(np.float32))).clamp(-1, 1)
    np.testing.assert_allclose(sess.run(None, {"obs": x})[0], want.detach().numpy(), atol=1e-6)
