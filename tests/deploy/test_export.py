import subprocess
import sys

import torch

from asvrl.deploy import export_controller
from asvrl.training import GaussianActor


def test_torchscript_parity_and_distance_clip(tmp_path):
    torch.manual_seed(0)
    actor = GaussianActor()
    scripted = export_controller(actor, tmp_path / "policy.pt")
    obs = torch.randn(1000, 8) * 3
    obs[:, 7] = torch.rand(1000) * 14
    clipped = obs.clone()
    clipped[:, 7] = clipped[:, 7].clamp(max=9.0)
    expected = actor(clipped)[0].clamp(-1, 1)
    torch.testing.assert_close(scripted(obs), expected, atol=1e-6, rtol=0)
    loaded = torch.jit.load(str(tmp_path / "policy.pt"))
    torch.testing.assert_close(loaded(obs), expected, atol=1e-6, rtol=0)
    # beyond 9 m the action no longer depends on d
    far = obs[:1].clone()
    far[0, 7] = 9.0
    farther = far.clone()
    farther[0, 7] = 20.0
    torch.testing.assert_close(loaded(far), loaded(farther))


def test_loads_in_a_process_without_asvrl(tmp_path):
    torch.manual_seed(1)
    actor = GaussianActor()
    export_controller(actor.state_dict(), tmp_path / "policy.pt")
    obs = torch.randn(4, 8)
    torch.save(obs, tmp_path / "obs.pt")
    expected = actor(obs)[0].clamp(-1, 1)
    code = (
        "import sys, torch\n"
        "m = torch.jit.load(sys.argv[1]); o = torch.load(sys.argv[2])\n"
        "assert 'asvrl' not in sys.modules\n"
        "print(','.join(f'{x:.7f}' for x in m(o).flatten().tolist()))\n"
    )
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path / "policy.pt"), str(tmp_path / "obs.pt")],
                         capture_output=True, text=True, check=True, cwd=tmp_path)  # fmt: skip
    got = torch.tensor([float(x) for x in out.stdout.strip().split(",")]).view(4, 2)
    torch.testing.assert_close(got, expected, atol=1e-6, rtol=0)
