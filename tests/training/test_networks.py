"""The update's backward layout (TallLinear) against torch's own autograd of nn.Linear."""

import pytest
import torch
from torch import nn

from asvrl.training.networks import Critic, GaussianActor, TallLinear, run_net


def _grads(layer: nn.Linear, x: torch.Tensor, g: torch.Tensor, layout: str | None):
    layer.zero_grad(set_to_none=True)
    x = x.clone().requires_grad_(True)
    y = layer(x) if layout is None else TallLinear.apply(x, layer.weight, layer.bias, layout == "reorder")
    y.backward(g)
    return y.detach(), x.grad, layer.weight.grad.clone(), layer.bias.grad.clone()


@pytest.mark.parametrize(("fan_in", "fan_out"), [(64, 1), (8, 64), (64, 64), (64, 2)])
def test_tall_linear_gives_torch_s_forward_and_gradients(fan_in, fan_out):
    torch.manual_seed(0)
    layer, x, g = nn.Linear(fan_in, fan_out), torch.randn(3000, fan_in), torch.randn(3000, fan_out)
    ref = _grads(layer, x, g, None)
    tall = _grads(layer, x, g, "tall")
    for a, b in zip(ref, tall):  # the "tall" layout is bit-identical: outer product == mm with K = 1
        assert torch.equal(a, b)
    # the reordered first-layer weight gradient is the same sum of 3000 O(1) terms in another order
    reo = _grads(layer, x, g, "reorder")
    for a, b in zip(ref, reo):
        torch.testing.assert_close(a, b, rtol=1e-5, atol=5e-4)
    # and both against a float64 hand computation: dW = g^T x, db = sum g, dx = g W
    w = layer.weight.detach().double()
    torch.testing.assert_close(reo[2].double(), g.double().T @ x.double(), rtol=1e-5, atol=1e-4)
    torch.testing.assert_close(reo[3].double(), g.double().sum(0), rtol=1e-5, atol=1e-4)
    torch.testing.assert_close(reo[1].double(), g.double() @ w, rtol=1e-5, atol=1e-4)


def test_the_networks_forward_is_unchanged_by_the_layout_and_grads_skip_a_frozen_input():
    torch.manual_seed(1)
    actor, critic, obs = GaussianActor(), Critic(), torch.randn(500, 8)
    ref = (actor(obs)[0], critic(obs))
    actor.backward_layout = critic.backward_layout = "reorder"
    assert torch.equal(actor(obs)[0], ref[0]) and torch.equal(critic(obs), ref[1])
    assert torch.equal(run_net(critic.net, obs), ref[1])
    critic(obs).sum().backward()  # the observation needs no gradient: only the parameters get one
    assert all(p.grad is not None for p in critic.parameters())
