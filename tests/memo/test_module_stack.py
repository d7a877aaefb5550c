"""The fused module stack (memo/networks/module_stack.py) computes what the plain torch ops of
ModularPolicy.modules_output_reference compute: outputs and every gradient, to float rounding,
on every shipped robot, at any batch size, with any subset of the weights frozen."""

from pathlib import Path

import pytest
import torch
from fake_env import modular_config

import morphogen
from memo.networks import build_policy
from memo.networks.modular import ModularPolicy, reference_forward

ROBOTS = sorted((Path(__file__).resolve().parents[2] / "robots").glob("*.yaml"))
TOL = {"rtol": 1e-4, "atol": 1e-5}  # float32 sums in another order, weights ~N(0, 0.5)


def _policy(robot, module_hidden=(6, 5), d=8, seed=0):
    cfg = modular_config(morphogen.build_file(robot).partition, 16, 14, d, module_hidden)
    torch.manual_seed(seed)
    policy = build_policy(cfg)
    with torch.no_grad():  # random weights everywhere, biases included (they start at zero)
        for p in policy.parameters():
            p.normal_(0, 0.5)
    return policy


def _inputs(policy, rows, seed=1):
    gen = torch.Generator().manual_seed(seed)
    obs = torch.randn(rows, policy.cfg.obs_dim, generator=gen)
    chunks = torch.randn(rows, policy.n_modules, policy.master_dim, generator=gen).requires_grad_()
    weight = torch.randn(rows, policy.cfg.act_dim, generator=gen)  # a loss that mixes the joints
    return obs, chunks, weight


def _output_and_grads(fn, policy, obs, chunks, weight):
    out = fn(obs, chunks)
    trained = [p for p in policy.modules_by_type.parameters() if p.requires_grad]
    grads = torch.autograd.grad((out * weight).sum(), [chunks, *trained])
    return [out, *grads]


def _assert_same(policy, rows):
    obs, chunks, weight = _inputs(policy, rows)
    fused = _output_and_grads(policy.modules_output, policy, obs, chunks, weight)
    plain = _output_and_grads(policy.modules_output_reference, policy, obs, chunks, weight)
    assert len(fused) == len(plain)
    for a, b in zip(fused, plain, strict=True):
        torch.testing.assert_close(a, b, **TOL)


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda p: p.stem)
def test_fused_stack_equals_the_plain_ops_on_every_shipped_robot(robot):
    policy = _policy(robot)
    for rows in (1, 7, 64):
        _assert_same(policy, rows)


@pytest.mark.parametrize("module_hidden", [(), (9,), (7, 6, 5)], ids=lambda h: f"hidden{len(h)}")
def test_fused_stack_equals_the_plain_ops_at_other_depths(module_hidden):
    _assert_same(_policy(ROBOTS[0], module_hidden=module_hidden), 5)


def test_frozen_modules_get_no_gradient_and_the_master_the_same_one():
    """A transfer: every module frozen, or one type frozen and one trained (--train-missing)."""
    policy = _policy("robots/hybrid-6.yaml")
    for p in policy.modules_by_type.parameters():
        p.requires_grad_(False)
    _assert_same(policy, 9)
    for p in policy.modules_by_type["leg"].parameters():
        p.requires_grad_(True)
    _assert_same(policy, 9)
    obs, chunks, weight = _inputs(policy, 9)
    (policy.modules_output(obs, chunks) * weight).sum().backward()
    assert all(p.grad is None for p in policy.modules_by_type["segment"].parameters())
    assert all(p.grad is not None for p in policy.modules_by_type["leg"].parameters())


def test_the_whole_policy_gradient_matches_through_the_master():
    policy = _policy("robots/centipede-6.yaml")
    obs, _, weight = _inputs(policy, 6)

    def grads():
        policy.zero_grad()
        (
            policy.action_mean(obs, noise_std=0.3, generator=torch.Generator().manual_seed(2)) * weight
        ).sum().backward()
        return {n: p.grad.clone() for n, p in policy.named_parameters() if p.grad is not None}

    fused = grads()
    with reference_forward():
        plain = grads()
    assert fused.keys() == plain.keys() and any(k.startswith("master.") for k in fused)
    for k in fused:
        torch.testing.assert_close(fused[k], plain[k], **TOL)


def test_rollout_actor_gives_the_action_mean():
    policy = _policy("robots/centipede-12.yaml")
    obs, _, _ = _inputs(policy, 8)
    out = torch.empty(8, policy.cfg.act_dim)
    with torch.inference_mode():
        got = policy.rollout_actor(8)(obs, out)
        want = policy.action_mean(obs)
    assert got.data_ptr() == out.data_ptr()
    torch.testing.assert_close(got, want, **TOL)
    with reference_forward(), torch.inference_mode():
        assert torch.equal(policy.rollout_actor(8)(obs), policy.action_mean(obs))


def test_reference_forward_switches_every_policy_and_restores():
    policy = _policy("robots/worm-6.yaml")
    obs, chunks, _ = _inputs(policy, 3)
    with reference_forward():
        assert not ModularPolicy.fused
        assert torch.equal(policy.modules_output(obs, chunks), policy.modules_output_reference(obs, chunks))
    assert ModularPolicy.fused


def test_gradient_wrt_the_observation_is_the_plain_ops_one():
    """The fused stack has no d/d obs; a caller asking for it (saliency) gets the plain ops."""
    policy = _policy("robots/centipede-6.yaml")
    obs, chunks, weight = _inputs(policy, 4)
    obs.requires_grad_()
    got = torch.autograd.grad((policy.modules_output(obs, chunks) * weight).sum(), obs)[0]
    want = torch.autograd.grad((policy.modules_output_reference(obs, chunks) * weight).sum(), obs)[0]
    torch.testing.assert_close(got, want, **TOL)


def test_a_second_derivative_is_refused_not_wrong():
    policy = _policy("robots/centipede-6.yaml")
    obs, chunks, weight = _inputs(policy, 4)
    (g,) = torch.autograd.grad((policy.modules_output(obs, chunks) * weight).sum(), chunks, create_graph=True)
    with pytest.raises(RuntimeError, match="once_differentiable|twice|does not require grad"):
        g.sum().backward()
