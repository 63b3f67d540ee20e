"""The bundle's TorchScript modules against the library, on random and edge inputs."""

import subprocess
import sys

import numpy as np
import pytest
import torch

from asvrl.deploy import DeployedPolicy
from asvrl.deploy.bundle import BundleError, export_bundle, load_bundle
from asvrl.envs.twin import observation_from
from asvrl.integration import NearestEligibleArbiter, lawnmower
from asvrl.nn import mlp
from asvrl.perception import CameraModel, Detection, glare_suppressed
from asvrl.perception.camera import with_attitude
from asvrl.testing.scenes import bottle_scene

WPS = lawnmower(5.0, 10.0)


@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    torch.manual_seed(0)
    policy = DeployedPolicy(mlp([8, 32, 32, 2], "ELU")).eval()
    d = export_bundle(torch.jit.script(policy), tmp_path_factory.mktemp("b") / "bundle", training_config={"seed": 0})
    mods, manifest = load_bundle(d)
    return d, mods, manifest, policy


def test_controller_matches_the_library_observation_and_policy(bundle):
    _, mods, _, policy = bundle
    rng = np.random.default_rng(0)
    n = 200
    pose = np.column_stack([rng.uniform(-20, 20, (n, 2)), rng.uniform(-4, 4, n)])
    vel = rng.normal(0, 0.4, (n, 3))
    goal = pose[:, :2] + rng.uniform(-15, 15, (n, 2))  # distances up to ~21 m: the 9 m clip matters
    prev = rng.uniform(-1, 1, (n, 2))
    got = mods["controller"](*(torch.tensor(a) for a in (pose, vel, goal, prev)))
    obs = torch.tensor(np.stack([observation_from(pose[i], vel[i], goal[i], prev[i]) for i in range(n)]))
    want = policy(obs)
    torch.testing.assert_close(got, want, atol=2e-5, rtol=1e-5)
    bad = torch.tensor(pose[:3]).clone()
    bad[1, 0] = float("nan")
    bad[2, 2] = float("inf")
    out = mods["controller"](bad, torch.tensor(vel[:3]), torch.tensor(goal[:3]), torch.tensor(prev[:3]))
    assert torch.isfinite(out).all() and out[1].abs().sum() == 0 and out[2].abs().sum() == 0 and out[0].abs().sum() > 0


def test_perception_projection_matches_the_camera_with_attitude(bundle):
    _, mods, _, _ = bundle
    cam = CameraModel()
    rng = np.random.default_rng(1)
    px = np.vstack([rng.uniform([0, 0], [cam.width, cam.height], (300, 2)),
                    [[0, 0], [cam.width - 1e-6, cam.height - 1e-6], [0, cam.height - 1], [cam.width, 500], [-1, 500],
                     [600, 5], [600, 40]]])  # fmt: skip
    for roll, pitch in ((0.0, 0.0), (0.03, -0.02), (-0.05, 0.04)):
        xy, ok = mods["perception"](torch.tensor(px), roll, pitch)
        ref, ref_ok = with_attitude(cam, roll, pitch).backproject_np(px)
        np.testing.assert_array_equal(ok.numpy(), ref_ok)
        # against OpenCV (undistortPoints iterated to 1e-12) the 6 Newton steps agree to 0.1 mm within
        # 100 m; rays grazing the horizon (points km away) amplify the last digits: relative 1e-4
        near = ref_ok & (np.hypot(ref[:, 0], ref[:, 1]) < 100.0)
        assert near.sum() > 250
        np.testing.assert_allclose(xy.numpy()[near], ref[near], atol=1e-4, rtol=1e-6)
        np.testing.assert_allclose(xy.numpy()[ref_ok], ref[ref_ok], rtol=1e-4)
        # the library's own torch path (the same 6 Newton steps; its attitude goes through a Rodrigues
        # round trip, ~1e-9 rad, which grazing rays turn into 1e-5 m at 70 m): relative 1e-6
        lib, lib_ok = with_attitude(cam, roll, pitch).backproject(torch.tensor(px))
        np.testing.assert_array_equal(ok.numpy(), lib_ok.numpy())
        np.testing.assert_allclose(xy.numpy()[near], lib.numpy()[near], atol=1e-7, rtol=1e-6)
        assert np.isnan(xy.numpy()[~ref_ok]).all()
        assert not ref_ok[-4] and not ref_ok[-3]  # outside the image
    assert not ok[-2]  # above the horizon


def test_perception_glare_suppression_matches_the_library_fast_mode(bundle):
    _, mods, _, _ = bundle
    raw = bottle_scene([(100, 80), (300, 200)], width=400, height=320, seed=2)
    ref = glare_suppressed(raw, "fast").astype(float)
    got = mods["perception"].glare_suppressed(torch.from_numpy(raw)).numpy()
    inner = (slice(2, -2), slice(2, -2))
    assert np.abs(got[inner] - ref[inner]).max() <= 1.0  # the library rounds to uint8


def test_arbiter_matches_nearest_eligible_on_random_sequences(bundle):
    _, mods, _, _ = bundle
    arb_t = mods["arbiter"]
    rng = np.random.default_rng(3)
    for trial in range(3):
        lib = NearestEligibleArbiter()
        lib.reset(WPS)
        state = arb_t.initial_state()
        mem, tour = state[:3], state[3]
        pos = np.array([-2.0, 0.0])
        for step in range(400):
            t = 0.1 * step
            pos = pos + rng.normal(0, 0.25, 2) + 0.05 * (WPS[min(lib.k, len(WPS) - 1)] - pos)
            n = int(rng.integers(0, 4)) if step % 5 == 0 else 0
            xy = pos + rng.uniform(-6, 6, (n, 2))
            dets = [Detection(pixel=(0.0, 0.0), stamp=t - 0.1, world=tuple(p)) for p in xy]
            g = lib.update(t, (*pos, 0.0), dets)
            # padded slots: 3 extra invalid rows with garbage (NaN) values
            pad_xy = np.vstack([xy, np.full((3, 2), np.nan)])
            pad_st = np.concatenate([np.full(n, t - 0.1), [np.nan, 0.0, 1e9]])
            pad_ok = np.concatenate([np.ones(n, bool), np.zeros(3, bool)])
            goal, src, *mem, tour = arb_t(t, torch.tensor([*pos, 0.0]), torch.tensor(pad_xy), torch.tensor(pad_st),
                                          torch.tensor(pad_ok), *mem, tour, torch.tensor(WPS), 1)  # fmt: skip
            want_src = {"waypoint": 0, "detection": 1, "done": 2}[g.source]
            assert src == want_src, (trial, step)
            if g.goal is None:
                assert torch.isnan(goal).all()
            else:
                np.testing.assert_allclose(goal.numpy(), g.goal, atol=1e-12)
            assert int(tour[0]) == g.waypoint_index
            assert int(mem[2].sum()) == len(lib.active)


def test_manifest_records_and_checks_everything(bundle, tmp_path):
    d, _, manifest, _ = bundle
    assert manifest["torch_version"] == str(torch.__version__) and manifest["training_config"] == {"seed": 0}
    assert manifest["arbiter"]["r_w"] == 1.5 and manifest["arbiter"]["capacity"] == 64
    assert manifest["calibration"]["fx"] == pytest.approx(870.83)
    import shutil

    bad = tmp_path / "bad"
    shutil.copytree(d, bad)
    with open(bad / "arbiter.pt", "ab") as f:
        f.write(b"x")
    with pytest.raises(BundleError, match="arbiter.pt: SHA-256"):
        load_bundle(bad)
    (bad / "controller.pt").unlink()
    with pytest.raises(BundleError, match="controller.pt is missing"):
        load_bundle(bad)
    with pytest.raises(BundleError, match="no manifest"):
        load_bundle(tmp_path)


def test_every_file_loads_in_a_process_without_asvrl(bundle):
    d, _, _, _ = bundle
    code = (
        "import sys, torch\n"
        f"d = {str(d)!r}\n"
        "c = torch.jit.load(d + '/controller.pt'); p = torch.jit.load(d + '/perception.pt'); a = torch.jit.load(d + '/arbiter.pt')\n"
        "u = c(torch.zeros(1, 3), torch.zeros(1, 3), torch.tensor([[4.0, 1.0]]), torch.zeros(1, 2))\n"
        "xy, ok = p(torch.tensor([[600.0, 500.0]]), 0.0, 0.0)\n"
        "img = p.glare_suppressed(torch.zeros(64, 64, dtype=torch.uint8))\n"
        "s = a.initial_state(); g = a(0.0, torch.zeros(3), torch.zeros(0, 2), torch.zeros(0), torch.zeros(0, dtype=torch.bool), *s, torch.tensor([[5.0, 0.0]]), 1)\n"
        "assert not [m for m in sys.modules if m.startswith('asvrl')]\n"
        "print(float(u.abs().max()), bool(ok[0]), tuple(img.shape), int(g[1]))\n"
    )  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd="/")
    assert out.returncode == 0, out.stderr[-2000:]
    vals = out.stdout.split()
    assert vals[1] == "True" and vals[-1] == "0"


def test_a_broken_manifest_or_module_is_a_bundle_error_naming_the_file(bundle, tmp_path):
    import shutil
    from pathlib import Path

    broken = tmp_path / "broken"
    shutil.copytree(Path(bundle[0]), broken)
    (broken / "manifest.yaml").write_text("format: 1\nfiles: [unclosed\n")
    with pytest.raises(BundleError, match="manifest.yaml: not readable YAML"):  # before: yaml's own error
        load_bundle(broken)
    (broken / "manifest.yaml").write_text("format: 1\nfiles: 3\n")
    with pytest.raises(BundleError, match="'files' must map"):  # before: AttributeError
        load_bundle(broken)
    from asvrl.deploy.bundle import _sha256

    (broken / "controller.pt").write_bytes(b"not a zip archive")
    files = {n: _sha256(broken / n) for n in ("controller.pt", "perception.pt", "arbiter.pt")}
    import yaml

    (broken / "manifest.yaml").write_text(yaml.safe_dump({"format": 1, "files": files}))
    with pytest.raises(BundleError, match="controller.pt: not a loadable TorchScript module"):  # before: torch's error
        load_bundle(broken)


@pytest.mark.parametrize("shape", [(5, 6), (4, 6), (2, 2), (0, 0), (8,)])
def test_the_bundles_glare_suppression_names_a_bad_mosaic(bundle, shape):
    # before: internal torch errors (reflect padding, shape mismatches) on odd or tiny mosaics
    _, mods, _, _ = bundle
    with pytest.raises(Exception, match="raw mosaic must be 2-D with sides divisible by 4"):
        mods["perception"].glare_suppressed(torch.zeros(shape, dtype=torch.uint8))


def test_the_manifest_declares_each_modules_signature_and_the_modules_keep_it(tmp_path):
    """TorchScript drops docstrings: the manifest carries each module's call, shapes and frames,
    and the loaded modules return what it declares."""
    import torch

    from asvrl.deploy import export_bundle, load_bundle
    from asvrl.training import GaussianActor

    mods, man = load_bundle(export_bundle(GaussianActor(), tmp_path / "b"))
    sig = man["signatures"]
    assert set(sig) == {"controller.pt", "perception.pt", "arbiter.pt"}
    assert "prev_command" in sig["controller.pt"]["inputs"] and "body u, v" in sig["controller.pt"]["inputs"]["velocity"]
    cmd = mods["controller"](torch.zeros(4, 3), torch.zeros(4, 3), torch.ones(4, 2), torch.zeros(4, 2))
    assert cmd.shape == (4, 2) and cmd.dtype == torch.float32  # "[..., 2] float32"
    xy, valid = mods["perception"](torch.tensor([[614.0, 300.0], [10.0, 5.0]]), 0.0, 0.0)
    assert xy.shape == (2, 2) and xy.dtype == torch.float64 and valid.dtype == torch.bool
    assert torch.isnan(xy[~valid]).all()  # "NaN where not valid"
    state = mods["arbiter"].initial_state()
    goal, source, *_ = mods["arbiter"](0.0, torch.zeros(3), torch.zeros(0, 2), torch.zeros(0), torch.zeros(0, dtype=torch.bool),
                                       *state, torch.tensor([[5.0, 0.0]]), 1)  # fmt: skip
    assert goal.shape == (2,) and source == 0  # no detection: the waypoint
