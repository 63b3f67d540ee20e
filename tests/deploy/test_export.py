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
    export_controller(actor, tmp_path / "policy.pt")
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


def test_export_from_a_checkpoint_keeps_the_actors_own_activation(tmp_path):
    from asvrl.checkpoint import save_checkpoint

    torch.manual_seed(2)
    actor = GaussianActor(hidden=(16, 8), activation="Tanh")
    save_checkpoint({"actor": actor.state_dict(), "actor_spec": actor.spec}, tmp_path / "checkpoint.pt")
    policy = export_controller(tmp_path / "checkpoint.pt", tmp_path / "policy.pt")
    obs = torch.randn(50, 8)
    torch.testing.assert_close(policy(obs), actor(obs)[0].clamp(-1, 1), atol=1e-6, rtol=0)
    # an ELU network with the same weights would give other commands: the activation came along
    elu = GaussianActor(hidden=(16, 8), activation="ELU")
    elu.load_state_dict(actor.state_dict())
    assert (elu(obs)[0].clamp(-1, 1) - policy(obs)).abs().max() > 1e-3


def test_non_finite_observation_gives_the_zero_command(tmp_path):
    policy = export_controller(GaussianActor(), tmp_path / "policy.pt")
    obs = torch.randn(4, 8)
    obs[1, 3] = float("nan")
    obs[2, 7] = float("inf")
    out = policy(obs)
    assert torch.isfinite(out).all()
    assert out[1].tolist() == [0.0, 0.0] and out[2].tolist() == [0.0, 0.0]
    assert out[0].abs().sum() > 0


def test_export_rejects_what_it_cannot_rebuild(tmp_path):
    import pytest

    with pytest.raises(TypeError, match="mean_network"):
        export_controller(GaussianActor().state_dict(), tmp_path / "p.pt")
