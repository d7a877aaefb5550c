"""The paper's last two MeMo ablations: a Jacobian penalty instead of noise during imitation
(`memo imitate --ablation jacobian`, the spec method memo-jacobian), and noise on the master
output during RL instead of imitation (`memo train --policy modular --master-noise S`,
rl-modular-noise)."""

import contextlib
import copy
import csv
import sys

import numpy as np
import pytest
import torch
from fake_env import FakeEnv, fake_partition, modular_config
from typer.testing import CliRunner

from memo.cli import app
from memo.imitation import (
    ImitationConfig,
    imitation_loss,
    jacobian_penalty,
    jacobian_sq_norm_estimate,
    train_epoch,
    unit_projections,
)
from memo.networks import PolicyConfig, build_policy
from memo.networks.modular import reference_forward
from memo.ppo import PPO, PPOConfig, evaluate, policy_loss
from memo.runs import RunDir, read_checkpoint

R = "robots/centipede-4.yaml"


def _modular(master_noise=0.0, d=8, seed=0):
    """A tiny modular policy on the fake partition (two 2-joint legs and a 1-joint body)."""
    cfg = modular_config(fake_partition(), 3, 2, d, master_noise=master_noise)
    torch.manual_seed(seed)
    return build_policy(cfg), cfg.structure


def _exact_jacobians(policy, obs: torch.Tensor) -> torch.Tensor:
    """d mean[b] / d chunks[b] for every sample: [B, A, L, D], by torch.autograd.functional."""
    chunks = policy.master_output(obs).detach()
    return torch.stack(
        [
            torch.autograd.functional.jacobian(
                lambda c, b=b: policy.modules_output_reference(obs[b : b + 1], c)[0], chunks[b : b + 1]
            )[:, 0]
            for b in range(len(obs))
        ]
    )


def _grown(policy, s):
    """The policy's last module layers scaled up from their 0.01-gain init, so that the modules'
    Jacobians are of the size a trained policy's are (and the estimator's test is not on ~0)."""
    with torch.no_grad():
        for net in policy.modules_by_type.values():
            net.weights[-1].mul_(100.0)
    return policy


# -- the Jacobian penalty ------------------------------------------------------------------------
def test_one_vjp_gives_every_module_block_and_nothing_across_modules():
    policy, s = _modular()
    _grown(policy, s)
    obs = torch.randn(3, s.size)
    J = _exact_jacobians(policy, obs)  # [B, A, L, D]
    for m, module in enumerate(s.modules):
        own = list(module.joint_ids)
        others = [a for a in range(s.n_joints) if a not in own]
        assert J[:, own, m].abs().sum() > 0  # a module's actions depend on its own chunk...
        assert torch.equal(J[:, others, m], torch.zeros_like(J[:, others, m]))  # ...and no other


def test_projection_estimate_is_unbiased_for_the_squared_frobenius_norm():
    policy, s = _modular()
    _grown(policy, s)
    B, K = 3, 20_000  # samples, projections per sample
    obs = torch.randn(B, s.size)
    exact = _exact_jacobians(policy, obs).pow(2).sum(dim=(1, 2, 3))  # [B]
    rows = obs.repeat(K, 1)  # row k * B + b is sample b
    chunks = policy.master_output(rows)
    mean = policy.modules_output_reference(rows, chunks)
    proj = unit_projections(K * B, s.n_joints, torch.Generator().manual_seed(0))
    assert torch.allclose(proj.norm(dim=1), torch.ones(K * B))
    est = jacobian_sq_norm_estimate(mean, chunks, proj).detach().view(K, B).double()
    se = est.std(0) / K**0.5
    assert torch.all((est.mean(0) - exact.double()).abs() < 4 * se), (est.mean(0), exact, se)
    assert torch.allclose(est.mean(0), exact.double(), rtol=0.03)
    # the estimate is the penalty's: coef * 1/2 * its batch mean (the reference's JacobianReg)
    pen = jacobian_penalty(mean, chunks, proj, coef=0.3)
    assert torch.isclose(pen, 0.3 * 0.5 * est.mean().float(), rtol=1e-4)


def test_the_penalty_gradient_is_the_exact_one():
    """With the A unit vectors as projections, the estimate averaged over them is ||J||_F^2
    exactly, and its gradient w.r.t. every weight that of the exact Jacobian's norm."""
    policy, s = _modular()
    _grown(policy, s)
    obs, A = torch.randn(2, s.size), s.n_joints
    rows = obs.repeat_interleave(A, 0)  # row b * A + a: sample b, projection e_a
    chunks = policy.master_output(rows)
    proj = torch.eye(A).repeat(len(obs), 1)
    est = jacobian_sq_norm_estimate(policy.modules_output_reference(rows, chunks), chunks, proj)
    got = torch.autograd.grad(est.mean(), list(policy.parameters()), allow_unused=True)

    def exact_norm():
        c = policy.master_output(obs)
        J = [
            torch.autograd.functional.jacobian(
                lambda x, b=b: policy.modules_output_reference(obs[b : b + 1], x)[0],
                c[b : b + 1],
                create_graph=True,
            )
            for b in range(len(obs))
        ]
        return sum(j.pow(2).sum() for j in J) / len(obs)

    assert torch.isclose(est.mean(), exact_norm(), rtol=1e-5)
    want = torch.autograd.grad(exact_norm(), list(policy.parameters()), allow_unused=True)
    n_nonzero = 0
    for g, w in zip(got, want, strict=True):
        if w is None:
            assert g is None or torch.count_nonzero(g) == 0
            continue
        assert torch.allclose(g, w, rtol=1e-4, atol=1e-7)
        n_nonzero += int(torch.count_nonzero(w) > 0)
    assert n_nonzero > 4  # master and module weights both get the penalty's gradient


def test_the_fused_stack_gives_no_second_derivative():
    """Why the penalty runs the modules in plain ops: the fused stack's backward is
    once_differentiable, so a create_graph VJP through it comes back detached, silently."""
    policy, s = _modular()
    obs = torch.randn(4, s.size)
    chunks = policy.master_output(obs)
    mean = policy.modules_output(obs, chunks)  # the fused ModuleStack
    (vjp,) = torch.autograd.grad(mean, chunks, torch.ones_like(mean), create_graph=True)
    assert not vjp.requires_grad
    chunks = policy.master_output(obs)
    (vjp,) = torch.autograd.grad(
        policy.modules_output_reference(obs, chunks), chunks, torch.ones_like(mean), create_graph=True
    )
    assert vjp.requires_grad


def _exact_mean_sq_norm(policy, obs) -> float:
    return float(_exact_jacobians(policy, obs).pow(2).sum(dim=(1, 2, 3)).mean())


def test_imitation_steps_with_the_penalty_lower_it():
    policy, s = _modular(d=16)
    gen = torch.Generator().manual_seed(0)
    obs = torch.randn(512, s.size, generator=gen)
    # labels the master must pass down: a function of the global obs, which the modules do not read
    labels = torch.tanh(obs[:, s.global_slice] @ torch.randn(s.global_dim, s.n_joints, generator=gen))
    fit = ImitationConfig(batch_size=64, noise_std=0.0)  # plain NLL: grows the Jacobians
    opt = torch.optim.Adam(policy.parameters(), lr=1e-2)
    for _ in range(4):
        train_epoch(policy, opt, obs, labels, fit, gen)
    probe = obs[:16]
    start = _exact_mean_sq_norm(policy, probe)
    assert start > 1e-3, start
    runs = {}
    for coef in (0.0, 1.0):
        student = copy.deepcopy(policy)
        cfg = ImitationConfig(batch_size=64, noise_std=0.0, penalty="jacobian", jacobian_coef=coef)
        o = torch.optim.Adam(student.parameters(), lr=1e-2)
        g = torch.Generator().manual_seed(1)
        for _ in range(3):
            train_epoch(student, o, obs, labels, cfg, g)
        runs[coef] = _exact_mean_sq_norm(student, probe)
    assert runs[1.0] < 0.5 * start and runs[1.0] < 0.5 * runs[0.0], (start, runs)


def test_jacobian_loss_adds_the_penalty_to_the_nll():
    policy, s = _modular()
    _grown(policy, s)
    obs, labels = torch.randn(32, s.size), torch.randn(32, s.n_joints)
    nll = imitation_loss(policy, obs, labels, ImitationConfig(noise_std=0.0), None)
    off = ImitationConfig(noise_std=0.0, penalty="jacobian", jacobian_coef=0.0)
    on = ImitationConfig(noise_std=0.0, penalty="jacobian", jacobian_coef=1.0)
    g = torch.Generator().manual_seed(2)
    assert torch.isclose(imitation_loss(policy, obs, labels, off, g), nll, rtol=1e-6)
    assert imitation_loss(policy, obs, labels, on, g) > nll + 1e-3
    with pytest.raises(ValueError, match="penalty must be one of"):
        ImitationConfig(penalty="hessian")
    with pytest.raises(ValueError, match="jacobian_coef"):
        ImitationConfig(penalty="jacobian", jacobian_coef=-1.0)


# -- noise during RL -----------------------------------------------------------------------------
def test_master_noise_is_stored_and_old_configs_read_as_none():
    policy, _ = _modular(master_noise=1.0)
    d = policy.cfg.to_dict()
    assert d["master_noise"] == 1.0 and PolicyConfig.from_dict(d).master_noise == 1.0
    del d["master_noise"]  # a config written before the setting
    assert PolicyConfig.from_dict(d).master_noise == 0.0
    with pytest.raises(ValueError, match="no master"):
        PolicyConfig(kind="mlp", obs_dim=3, act_dim=2, master_noise=1.0)
    with pytest.raises(ValueError, match="master_noise"):
        _modular(master_noise=-0.5)


@pytest.mark.parametrize("fused", [True, False])
def test_the_rollout_actor_draws_noise_and_action_mean_stays_deterministic(fused):
    noisy, s = _modular(master_noise=1.0)
    clean, _ = _modular(master_noise=0.0)  # the same weights (seed)
    obs = torch.randn(8, s.size)
    with torch.inference_mode(), contextlib.nullcontext() if fused else reference_forward():
        _check_rollout_actor(noisy, clean, obs)


def _check_rollout_actor(noisy, clean, obs):
    assert torch.equal(noisy.action_mean(obs), clean.action_mean(obs))  # evaluation: no noise
    assert torch.equal(noisy.rollout_actor(8)(obs), clean.rollout_actor(8)(obs))
    actor = noisy.rollout_actor(8, 1.0, torch.Generator().manual_seed(3))
    first, second = actor(obs).clone(), actor(obs).clone()
    assert not torch.allclose(first, clean.action_mean(obs)) and not torch.allclose(first, second)
    # each call: the master output + a fresh N(0, 1) draw [8, L, D], as action_mean's noise
    g = torch.Generator().manual_seed(3)
    assert torch.allclose(first, noisy.action_mean(obs, 1.0, g), atol=1e-5)
    assert torch.allclose(second, noisy.action_mean(obs, 1.0, g), atol=1e-5)


def _ppo(master_noise, seed=0):
    env = FakeEnv(num_envs=4, seed=seed)
    policy, _ = _modular(master_noise=master_noise, seed=seed)
    cfg = PPOConfig(total_steps=64 * 4 * 2, num_envs=4, num_steps=64, minibatches=4, epochs=2)
    return PPO(env, policy, cfg, seed=seed)


def test_ppo_without_master_noise_is_the_path_of_a_policy_without_the_setting():
    a, b = _ppo(0.0), _ppo(0.0)
    del b.policy.master_noise  # as a policy that never had it: getattr's default
    for _ in range(2):
        ra, rb = a.iterate(), b.iterate()
        assert {k: v for k, v in ra.items() if not k.endswith("_s")} == {
            k: v for k, v in rb.items() if not k.endswith("_s")
        }
    assert all(torch.equal(p, q) for p, q in zip(a.policy.parameters(), b.policy.parameters(), strict=True))


def test_ppo_with_master_noise_acts_and_updates_noisily_and_evaluates_without():
    noisy, clean = _ppo(1.0), _ppo(0.0)
    noisy._reset()  # what iterate() does first
    rollout, _ = noisy.collect()
    means = noisy._buffers["means"].view(-1, noisy.env.act_dim)
    with torch.no_grad():
        det = noisy.policy.action_mean(rollout["obs"].view(-1, noisy.env.obs_dim))
    assert not torch.allclose(means, det, atol=1e-3)  # the rollout's actions: under the noise
    # the update's forward draws afresh, from the trainer's generator
    mb = {k: v.reshape(-1, *v.shape[2:])[:64] for k, v in rollout.items()}
    with torch.no_grad():
        l1 = policy_loss(noisy.policy, mb, noisy.cfg, torch.Generator().manual_seed(0))[0]
        l2 = policy_loss(noisy.policy, mb, noisy.cfg, torch.Generator().manual_seed(1))[0]
        l0 = policy_loss(clean.policy, mb, clean.cfg, torch.Generator().manual_seed(0))[0]
    assert l1 != l2 and l1 != l0
    # evaluation: the mean action, no noise: the same returns as the same weights without it
    clean.policy.load_state_dict(noisy.policy.state_dict())
    got = evaluate(FakeEnv(num_envs=2, seed=5), noisy.policy, noisy.norm, 4)
    want = evaluate(FakeEnv(num_envs=2, seed=5), clean.policy, noisy.norm, 4)
    assert got == want


def test_ppo_with_master_noise_is_reproducible_from_its_seed():
    a, b = _ppo(1.0, seed=4), _ppo(1.0, seed=4)
    for _ in range(2):
        a.iterate(), b.iterate()
    assert all(torch.equal(p, q) for p, q in zip(a.policy.parameters(), b.policy.parameters(), strict=True))


# -- the commands --------------------------------------------------------------------------------
def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


TINY = ["--num-envs", "2", "--num-steps", "256", "--minibatches", "2", "--epochs", "1", "--quiet"]


def test_train_with_master_noise_resumes_with_it_and_transfers_without(tmp_path):
    src = tmp_path / "noisy"
    r = run("train", R, "--policy", "modular", "--master-noise", 1.0, "--steps", 2048, "--out", src, *TINY)
    assert r.exit_code == 0, r.output
    run_dir = RunDir.existing(src)
    assert run_dir.read_config()["net"]["master_noise"] == 1.0
    assert read_checkpoint(run_dir.latest)["policy_config"]["master_noise"] == 1.0
    # --resume continues with the stored std (a flag given now is not the run's)
    r = run("train", R, "--policy", "modular", "--steps", 2560, "--out", src, "--resume", *TINY)
    assert r.exit_code == 0, r.output
    ckpt = read_checkpoint(run_dir.latest)
    assert ckpt["global_step"] == 2560 and ckpt["policy_config"]["master_noise"] == 1.0
    # evaluation is deterministic: the same return twice in one process
    first, second = run("eval", src, "--episodes", 2), run("eval", src, "--episodes", 2)
    assert first.exit_code == 0 and first.output == second.output, first.output
    # transfer: the new master trains without noise
    out = tmp_path / "t"
    r = run("transfer", "--from", src, "--to", "robots/centipede-6.yaml", "--steps", 512, "--out", out, *TINY)
    assert r.exit_code == 0, r.output
    assert RunDir.existing(out).read_config()["net"]["master_noise"] == 0.0
    assert read_checkpoint(RunDir.existing(out).latest)["policy_config"]["master_noise"] == 0.0


def test_master_noise_is_refused_where_there_is_no_master(tmp_path):
    r = run(
        "train", R, "--policy", "mlp", "--master-noise", 1.0, "--steps", 512, "--out", tmp_path / "x", *TINY
    )
    assert r.exit_code == 1 and "--policy modular" in r.output
    r = run(
        "train",
        R,
        "--policy",
        "modular",
        "--master-noise",
        -1,
        "--steps",
        512,
        "--out",
        tmp_path / "y",
        *TINY,
    )
    assert r.exit_code == 1 and "--master-noise" in r.output
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


def test_imitate_with_the_jacobian_ablation(tmp_path):
    expert = tmp_path / "expert"
    r = run("train", R, "--steps", 512, "--out", expert, *TINY)
    assert r.exit_code == 0, r.output
    common = ["--expert", expert, "--iterations", 2, "--steps-per-iter", 32, "--num-envs", 2]
    common += ["--val-episodes", 2, "--batch-size", 64, "--quiet"]
    r = run("imitate", *common, "--out", tmp_path / "jac", "--ablation", "jacobian", "--penalty-coef", 2.0)
    assert r.exit_code == 0, r.output
    im = RunDir.existing(tmp_path / "jac").read_config()["imitation"]
    assert (im["penalty"], im["noise_std"]) == ("jacobian", 0.0)
    assert (im["jacobian_coef"], im["penalty_coef"]) == (2.0, 1e-3)
    with (tmp_path / "jac" / "metrics.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 and all(np.isfinite(float(r["train_loss"])) for r in rows)
    r = run("imitate", *common, "--out", tmp_path / "bad", "--penalty-coef", 2.0)  # noise: no penalty
    assert r.exit_code == 1 and "--penalty-coef" in r.output


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"]))
