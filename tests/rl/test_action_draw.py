"""``squid.rl.action_draw.ReadFreeGaussian`` draws rsl-rl's actions bit for bit, without torch.normal's host read."""

from __future__ import annotations

import copy

import pytest
import torch
from rsl_rl.modules.distribution import GaussianDistribution

from squid.rl.action_draw import ReadFreeGaussian


def _pair(std_type: str):
    dist = GaussianDistribution(12, init_std=0.7, std_type=std_type)
    with torch.no_grad():  # a per-joint std, as a trained actor has
        (dist.std_param if std_type == "scalar" else dist.log_std_param).add_(torch.linspace(-0.3, 0.3, 12))
    new = copy.deepcopy(dist)
    assert ReadFreeGaussian.adopt(type("M", (), {"distribution": new})())
    return dist, new


@pytest.mark.parametrize("std_type", ["scalar", "log"])
def test_the_draw_is_rsl_rls_bit_for_bit_and_leaves_the_generator_alike(std_type):
    ref, new = _pair(std_type)
    mean = torch.randn(4096, 12, generator=torch.Generator().manual_seed(1))
    for d in (ref, new):
        d.update(mean)
    torch.manual_seed(5)
    a = ref.sample()
    state_ref = torch.get_rng_state()
    torch.manual_seed(5)
    b = new.sample()
    assert torch.equal(a, b)
    assert torch.equal(torch.get_rng_state(), state_ref)  # the next draw of the rollout is rsl-rl's too
    assert not b.requires_grad


def test_it_never_calls_torch_normal_with_a_tensor_std(monkeypatch):
    """torch.normal(mean, std) with a tensor std is the call whose check reads the GPU."""
    _, new = _pair("scalar")
    new.update(torch.zeros(8, 12))

    def refuse(*args, **kwargs):
        raise AssertionError("torch.normal called")
    monkeypatch.setattr(torch, "normal", refuse)
    assert new.sample().shape == (8, 12)


def test_adopt_keeps_the_state_dict_and_leaves_other_distributions_alone():
    ref, new = _pair("scalar")
    assert type(new) is ReadFreeGaussian and new.state_dict().keys() == ref.state_dict().keys()
    assert not ReadFreeGaussian.adopt(type("M", (), {"distribution": None})())
    assert not ReadFreeGaussian.adopt(type("M", (), {"distribution": new})())  # already adopted


def test_the_runner_draws_with_it(env):
    from legged_gym_style_configs.go2.go2_config import Go2FlatCfgPPO
    from squid.rl.config import ppo_runner_dict
    from squid.rl.runner import SquidOnPolicyRunner

    cfg = ppo_runner_dict(Go2FlatCfgPPO())
    assert type(SquidOnPolicyRunner(env, cfg, device="cpu").alg.actor.distribution) is ReadFreeGaussian
    off = SquidOnPolicyRunner(env, {**cfg, "read_free_draw": False}, device="cpu")
    assert type(off.alg.actor.distribution) is GaussianDistribution
