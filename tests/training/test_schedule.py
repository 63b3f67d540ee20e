import pytest
import torch

from asvrl.training import adaptive_lr, gaussian_kl


@pytest.mark.parametrize(
    "lr,kl,expected",
    [
        (5e-4, 0.05, 5e-4 / 1.5),  # KL > 2 x desired: decrease
        (5e-4, 0.02, 5e-4),  # exactly 2 x desired: unchanged
        (5e-4, 0.001, 5e-4 * 1.5),  # KL < desired / 2: increase
        (5e-4, 0.0, 5e-4),  # KL 0 (rsl_rl requires KL > 0 to increase)
        (1.2e-5, 1.0, 1e-5),  # floor
        (9e-3, 1e-4, 1e-2),  # cap
        (5e-4, 0.01, 5e-4),  # in the band
    ],
)
def test_adaptive_lr_rule(lr, kl, expected):
    assert adaptive_lr(lr, kl, desired_kl=0.01) == pytest.approx(expected)


def test_gaussian_kl_matches_monte_carlo():
    g = torch.Generator().manual_seed(0)
    loc0, loc1 = torch.tensor([0.2, -0.5]), torch.tensor([0.5, -0.1])
    s0, s1 = torch.tensor([1.0, 0.6]), torch.tensor([0.8, 0.9])
    p, q = torch.distributions.Normal(loc0, s0), torch.distributions.Normal(loc1, s1)
    x = loc0 + s0 * torch.randn(400_000, 2, generator=g)
    mc = (p.log_prob(x) - q.log_prob(x)).sum(-1).mean()
    assert gaussian_kl(loc0, s0, loc1, s1).item() == pytest.approx(mc.item(), rel=0.02)
    exact = torch.distributions.kl_divergence(p, q).sum()
    assert gaussian_kl(loc0, s0, loc1, s1).item() == pytest.approx(exact.item(), rel=1e-5)
    assert gaussian_kl(loc0, s0, loc0, s0).item() == pytest.approx(0.0, abs=1e-7)
