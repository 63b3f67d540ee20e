"""The networks' input feature layer and its round trip through export."""

import math

import pytest
import torch

from asvrl.nn import LineOfSightFeatures, policy_mlp


def test_line_of_sight_features_hand_computed():
    # u = 0.5, v = 0.3, goal bearing 90 deg (to port): closing speed = v = 0.3, drift across = -u = -0.5
    obs = torch.tensor([[0.1, 0.2, 0.5, 0.3, 0.0, 0.0, 1.0, 4.0]])
    out = LineOfSightFeatures()(obs)
    torch.testing.assert_close(out, torch.tensor([[0.1, 0.2, 0.5, 0.3, 0.0, 0.0, 1.0, 4.0, 0.3, -0.5]]))
    b = math.radians(30)  # straight ahead speed 1 toward a goal 30 deg off: closing cos 30, across -sin 30
    out = LineOfSightFeatures()(torch.tensor([0, 0, 1.0, 0, 0, math.cos(b), math.sin(b), 2.0]))
    torch.testing.assert_close(out[8:], torch.tensor([math.cos(b), -math.sin(b)]))


def test_policy_mlp_with_features_takes_the_8d_observation_and_scripts():
    net = policy_mlp(8, (16, 16), 2, features="los")
    assert isinstance(net[0], LineOfSightFeatures) and net[1].in_features == 10
    scripted = torch.jit.script(net)
    x = torch.randn(5, 8)
    torch.testing.assert_close(scripted(x), net(x))
    with pytest.raises(ValueError, match="unknown features 'fourier'"):
        policy_mlp(8, (16,), 2, features="fourier")


def test_exported_controller_keeps_the_feature_layer(tmp_path):
    from asvrl.deploy import export_controller
    from asvrl.training import PPOConfig
    from asvrl.training.networks import GaussianActor

    actor = GaussianActor(hidden=(16, 16), features="los")
    obs = torch.randn(7, 8)
    obs[:, 7] = obs[:, 7].abs()  # distances within the controller's range
    policy = export_controller(actor, tmp_path / "policy.pt")
    expected = actor.mean_network()(obs).clamp(-1, 1)
    torch.testing.assert_close(policy(obs), expected)
    assert actor.spec["features"] == "los"
    with pytest.raises(ValueError, match="features must be one of"):
        PPOConfig(features="xyz")
