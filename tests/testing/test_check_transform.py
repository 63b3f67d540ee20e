"""check_transform passes a correct transform and names what a broken one gets wrong."""

import pytest
import torch
from torchrl.envs.transforms import Transform

from asvrl.testing import CHECKS, check_transform
from asvrl.transforms import ThrusterLoE


class InPlaceHalf(Transform):
    """Halves the command in place: the change leaks into the policy's stored action."""

    def __init__(self):
        super().__init__(in_keys_inv=["action"], out_keys_inv=["action"])

    def _inv_call(self, td):
        if "action" in td.keys():
            td.get("action").mul_(0.5)
        return td


class UndeclaredKey(Transform):
    """Writes an entry its specs do not declare."""

    def _step(self, td, next_td):
        next_td.set("extra", torch.zeros(*next_td.batch_size, 1))
        return next_td


def test_a_correct_transform_passes():
    check_transform(lambda: ThrusterLoE(0.3))


def test_an_in_place_action_change_is_caught_by_name():
    with pytest.raises(AssertionError, match="action is untouched"):
        check_transform(InPlaceHalf)


def test_an_undeclared_entry_fails_the_spec_item():
    with pytest.raises(AssertionError, match="single env"):
        check_transform(UndeclaredKey)


def test_the_items_are_listed():
    assert len(CHECKS) == 8 and "partial resets" in CHECKS
