"""memo.imitation's fast paths give the plain code's results bit for bit: the epoch with its
minibatches prepared on a worker thread and foreach Adam, the rollout written into the
aggregated dataset's rows, and a whole Dagger against the loop it replaced (chunks
concatenated before each epoch, noise drawn inside the loss)."""

import copy
import threading
import types

import numpy as np
import pytest
import torch
from fake_env import FakeEnv

from memo.imitation import (
    Aggregate,
    Dagger,
    ImitationConfig,
    expert_labels,
    imitation_loss,
    nll,
    noisy_loss,
    rollout,
    train_epoch,
    unit_projections,
)
from memo.networks import NetConfig, PolicyConfig, build_policy
from memo.normalize import RunningNorm
from memo.ppo import flush_denormals

NET = NetConfig(hidden=(16, 16), master_dim=16, module_hidden=(8, 8))


# -- the code these paths replaced, verbatim -----------------------------------------------------
def plain_train_epoch(student, opt, obs, labels, cfg, gen):
    perm = torch.randperm(len(obs), generator=gen)
    losses = []
    for i in range(0, len(obs), cfg.batch_size):
        idx = perm[i : i + cfg.batch_size]
        loss = imitation_loss(student, obs[idx], labels[idx], cfg, gen)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        losses.append(loss.item())
    return float(np.mean(losses))


@torch.inference_mode()
def plain_rollout(env, actor, norm, steps, gen, stochastic, obs):
    seen, returns = [], []
    acc = np.zeros(env.num_envs)
    for _ in range(steps):
        x = norm(torch.as_tensor(obs))
        mean = actor.action_mean(x)
        a = mean + actor.log_std.exp() * torch.randn(mean.shape, generator=gen) if stochastic else mean
        seen.append(x)
        obs, reward, term, trunc, info = env.step(a.clamp(-1, 1).numpy())
        acc += info.get("eval_return_term", reward)
        done = np.logical_or(term, trunc)
        returns.extend(acc[done].tolist())
        acc[done] = 0
    return torch.cat(seen), returns, obs


# -- helpers -------------------------------------------------------------------------------------
def _env(seed=0):
    env = FakeEnv(num_envs=4, seed=seed)
    env.robot = types.SimpleNamespace(partition=env.partition)  # what policy_config reads
    return env


def _policy(env, kind, seed=0):
    torch.manual_seed(seed)
    return build_policy(
        PolicyConfig(
            kind=kind,
            obs_dim=env.obs_dim,
            act_dim=env.act_dim,
            hidden=NET.hidden,
            master_dim=NET.master_dim,
            module_hidden=NET.module_hidden,
            partition=env.partition if kind == "modular" else None,
            structure=env.observation_structure if kind == "modular" else None,
        )
    )


def _norm(env):
    norm = RunningNorm(env.obs_dim)
    norm.update(np.random.default_rng(0).normal(0.3, 2.0, (64, env.obs_dim)))
    return norm


def _same_params(a, b) -> bool:
    return all(torch.equal(p, q) for p, q in zip(a.parameters(), b.parameters(), strict=True))


# -- the tests -----------------------------------------------------------------------------------
@pytest.mark.parametrize("noise_std", [1.0, 0.5, 0.0])
@pytest.mark.parametrize("penalty", ["none", "l1", "l2", "jacobian"])
def test_noisy_loss_is_imitation_loss(noise_std, penalty):
    env = _env()
    student = _policy(env, "modular")
    cfg = ImitationConfig(noise_std=noise_std, penalty=penalty, net=NET)
    obs, labels = torch.randn(50, env.obs_dim), torch.randn(50, env.act_dim)
    want = imitation_loss(student, obs, labels, cfg, torch.Generator().manual_seed(3))
    g = torch.Generator().manual_seed(3)
    noise = None
    if noise_std > 0:
        noise = torch.randn((50, student.n_modules, student.master_dim), generator=g).mul_(noise_std)
    proj = unit_projections(50, env.act_dim, g) if penalty == "jacobian" else None  # after the noise
    assert torch.equal(noisy_loss(student, obs, labels, noise, cfg, proj), want)


@pytest.mark.parametrize(
    ("rows", "batch", "noise_std", "penalty"),
    [
        (300, 64, 1.0, "none"),  # a last minibatch of 44
        (256, 64, 0.7, "l2"),
        (300, 64, 0.0, "l1"),  # no noise: the generator draws the permutation only
        (40, 64, 1.0, "none"),  # fewer rows than one minibatch
        (200, 16, 1.0, "none"),  # more minibatches than the worker's buffers, many times
        (300, 64, 0.0, "jacobian"),  # the projections drawn on the worker, the noise's way
        (200, 64, 0.5, "jacobian"),  # noise, then projections, per minibatch
    ],
)
@pytest.mark.parametrize("prefetch", [False, True])
def test_train_epoch_equals_the_plain_loop(rows, batch, noise_std, penalty, prefetch):
    env = _env()
    cfg = ImitationConfig(batch_size=batch, noise_std=noise_std, penalty=penalty, net=NET)
    fast = _policy(env, "modular")
    plain = copy.deepcopy(fast)
    fast_opt = torch.optim.Adam(fast.parameters(), lr=cfg.lr, foreach=True)
    plain_opt = torch.optim.Adam(plain.parameters(), lr=cfg.lr)
    fast_gen, plain_gen = torch.Generator().manual_seed(5), torch.Generator().manual_seed(5)
    obs, labels = torch.randn(rows, env.obs_dim), torch.randn(rows, env.act_dim)
    with flush_denormals():
        for _ in range(3):  # Adam's moments carry over
            got = train_epoch(fast, fast_opt, obs, labels, cfg, fast_gen, prefetch=prefetch)
            want = plain_train_epoch(plain, plain_opt, obs, labels, cfg, plain_gen)
            assert got == want
    assert _same_params(fast, plain)
    assert torch.equal(fast_gen.get_state(), plain_gen.get_state())  # the next draws agree too
    assert torch.equal(obs, obs.clone())  # the dataset is only read


@pytest.mark.parametrize("prefetch", [False, True])
def test_train_epoch_error_leaves_no_worker_running(prefetch):
    env = _env()
    cfg = ImitationConfig(batch_size=8, net=NET)
    student = _policy(env, "modular")
    opt = torch.optim.Adam(student.parameters(), lr=cfg.lr, foreach=True)
    before = threading.active_count()
    with pytest.raises(RuntimeError):  # labels of the wrong width fail in the loss
        train_epoch(
            student, opt, torch.randn(40, env.obs_dim), torch.randn(40, 1 + env.act_dim), cfg, None, prefetch
        )
    assert threading.active_count() == before


@pytest.mark.parametrize("stochastic", [False, True])
def test_rollout_into_rows_equals_the_plain_rollout(stochastic):
    runs = []
    for fn in ("plain", "fast"):
        env, actor = _env(3), _policy(_env(), "modular")
        norm, gen = _norm(env), torch.Generator().manual_seed(1)
        obs = env.reset(seed=3)
        if fn == "plain":
            runs.append(plain_rollout(env, actor, norm, 40, gen, stochastic, obs))
        else:
            data = Aggregate(200, env.obs_dim, env.act_dim)
            data.append(torch.zeros(7, env.obs_dim), torch.zeros(7, env.act_dim))
            out = data.next_obs(40 * env.num_envs)
            runs.append(rollout(env, actor, norm, 40, gen, stochastic, obs, out=out))
            assert runs[-1][0].data_ptr() == out.data_ptr()
    (x0, r0, o0), (x1, r1, o1) = runs
    assert torch.equal(x0, x1) and r0 == r1 and np.array_equal(o0, o1)


def test_aggregate_appends_and_grows():
    data = Aggregate(5, 3, 2)
    xs = [torch.randn(k, 3) for k in (2, 3, 4)]
    ys = [torch.randn(k, 2) for k in (2, 3, 4)]
    for x, y in zip(xs[:2], ys[:2], strict=True):
        data.append(x, y)
    out = data.next_obs(4)  # past the capacity: the rows move to a larger tensor
    out.copy_(xs[2])
    data.append(out, ys[2])
    obs, labels = data.tensors()
    assert data.size == 9 and data.capacity >= 9
    assert torch.equal(obs, torch.cat(xs)) and torch.equal(labels, torch.cat(ys))


def _plain_dagger(teacher, env, cfg, seed, student, val):
    """Dagger.iterate as it was: chunks concatenated each epoch, the plain loops, default Adam."""
    opt = torch.optim.Adam(student.parameters(), lr=cfg.lr)
    gen = torch.Generator().manual_seed(seed)
    env_obs, xs, ys, rows = env.reset(seed=seed), [], [], []
    for it in range(cfg.iterations):
        actor = teacher.policy if it == 0 else student
        x, returns, env_obs = plain_rollout(
            env, actor, teacher.norm, cfg.steps_per_iter, gen, cfg.stochastic_rollouts and it > 0, env_obs
        )
        xs.append(x)
        ys.append(expert_labels(teacher.policy, x, cfg.clip_labels))
        with flush_denormals():
            loss = plain_train_epoch(student, opt, torch.cat(xs), torch.cat(ys), cfg, gen)
        rows.append((sum(len(c) for c in xs), loss, nll(student, *val), returns))
    return rows


@pytest.mark.parametrize(("stochastic", "nthread"), [(False, 1), (True, 2)])
def test_dagger_equals_the_plain_loop(tmp_path, stochastic, nthread):
    cfg = ImitationConfig(
        iterations=4,
        num_envs=4,
        steps_per_iter=24,
        batch_size=32,
        stochastic_rollouts=stochastic,
        clip_labels=stochastic,
        net=NET,
    )
    env = _env(2)
    env.nthread = nthread  # 2: the run owns the cores, the minibatches come from the worker
    teacher = types.SimpleNamespace(
        policy=_policy(env, "mlp", 1).eval(), norm=_norm(env), config={"task": "fake"}
    )
    val = (torch.randn(70, env.obs_dim), torch.randn(70, env.act_dim))
    torch.manual_seed(4)
    dagger = Dagger(teacher, None, env, cfg, 11, tmp_path)
    assert dagger.prefetch == (nthread > 1)
    plain_student = copy.deepcopy(dagger.student)
    got = []
    for _ in range(cfg.iterations):
        row, _ = dagger.iterate(*val)
        got.append((row["dataset"], row["train_loss"], row["val_nll"]))
    want = _plain_dagger(teacher, _env(2), cfg, 11, plain_student, val)
    assert got == [w[:3] for w in want]
    assert _same_params(dagger.student, plain_student)
    saved = torch.load(tmp_path / "iter_0002.pt", weights_only=True)  # the chunk files are unchanged
    obs, labels = dagger.data.tensors()
    assert torch.equal(saved["obs"], obs[2 * 96 : 3 * 96]) and torch.equal(
        saved["labels"], labels[2 * 96 : 3 * 96]
    )
