import math

import numpy as np
import pytest
import torch
from fake_env import FakeEnv

from memo.networks import PolicyConfig, build_policy
from memo.normalize import RunningNorm, _column_moments
from memo.ppo import (
    PPO,
    STAT_NAMES,
    FlatParameters,
    PPOConfig,
    compute_gae,
    evaluate,
    gaussian_log_prob,
    normalize_advantages,
)


def test_gae_against_hand_computation():
    g, lam = 0.9, 0.8
    r = torch.tensor([[1.0], [2.0], [3.0]])
    v = torch.tensor([[0.5], [1.0], [1.5]])
    d = torch.tensor([[0.0], [1.0], [0.0]])  # the episode ends with transition 1
    last = torch.tensor([2.0])
    # by hand, backwards:
    d2 = 3 + g * 2.0 - 1.5  # 3.3
    a2 = d2
    d1 = 2 - 1.0  # done: no bootstrap, no carry
    a1 = d1
    d0 = 1 + g * 1.0 - 0.5  # 1.4
    a0 = d0 + g * lam * a1  # 1.4 + 0.72
    adv, ret = compute_gae(r, v, d, last, g, lam)
    assert torch.allclose(adv[:, 0], torch.tensor([a0, a1, a2]))
    assert torch.allclose(ret, adv + v)


def test_gae_batch_columns_are_independent():
    T, B = 7, 3
    gen = torch.Generator().manual_seed(0)
    r, v = torch.randn(T, B, generator=gen), torch.randn(T, B, generator=gen)
    d = (torch.rand(T, B, generator=gen) > 0.7).float()
    last = torch.randn(B, generator=gen)
    adv, _ = compute_gae(r, v, d, last, 0.99, 0.95)
    for b in range(B):
        a1, _ = compute_gae(r[:, b : b + 1], v[:, b : b + 1], d[:, b : b + 1], last[b : b + 1], 0.99, 0.95)
        assert torch.allclose(adv[:, b], a1[:, 0])


def _trainer(seed, kind="mlp", steps=64, total=64 * 4 * 3, **ppo):
    env = FakeEnv(num_envs=4, seed=seed)
    s = env.observation_structure
    pcfg = PolicyConfig(
        kind=kind,
        obs_dim=env.obs_dim,
        act_dim=env.act_dim,
        hidden=(32, 32),
        master_dim=16,
        partition=env.partition if kind == "modular" else None,
        structure=s if kind == "modular" else None,
    )
    torch.manual_seed(seed)  # network init only; everything else goes through generators
    policy = build_policy(pcfg)
    cfg = PPOConfig(total_steps=total, num_envs=4, num_steps=steps, epochs=2, minibatches=4, **ppo)
    return PPO(env, policy, cfg, seed=seed)


def test_two_runs_with_the_same_seed_are_identical():
    rows = []
    for _ in range(2):
        tr = _trainer(3, kind="modular")
        rows.append([tr.iterate() for _ in range(2)])
        rows[-1].append(torch.cat([p.flatten() for p in tr.policy.parameters()]))
    for a, b in zip(rows[0][:2], rows[1][:2], strict=True):
        assert a["return"] == b["return"] and a["pg_loss"] == b["pg_loss"]
    assert torch.equal(rows[0][2], rows[1][2])


@pytest.mark.parametrize("kind", ["mlp", "modular"])
def test_critic_thread_gives_the_same_update_bit_for_bit(kind):
    runs = []
    for critic_thread in (False, True):
        tr = _trainer(4, kind=kind, critic_thread=critic_thread)
        assert (tr._critic_thread is not None) == critic_thread
        rows = [tr.iterate() for _ in range(2)]
        runs.append((rows, torch.cat([p.flatten() for p in tr.policy.parameters()])))
    (rows_a, params_a), (rows_b, params_b) = runs
    assert torch.equal(params_a, params_b)
    for a, b in zip(rows_a, rows_b, strict=True):
        assert [a[k] for k in STAT_NAMES] == [b[k] for k in STAT_NAMES]


def test_resume_equals_uninterrupted():
    full = _trainer(5)
    for _ in range(3):
        full.iterate()
    first = _trainer(5)
    first.iterate()
    state = first.state_dict()
    resumed = _trainer(5)
    resumed.load_state_dict(state)
    for _ in range(2):
        resumed.iterate()
    for p, q in zip(full.policy.parameters(), resumed.policy.parameters(), strict=True):
        assert torch.allclose(p, q)
    assert np.allclose(full.norm.mean, resumed.norm.mean)


def test_ppo_learns_the_fake_task():
    torch.manual_seed(0)
    tr = _trainer(0, kind="modular", steps=128, total=128 * 4 * 25)
    tr.cfg.epochs, tr.cfg.minibatches, tr.cfg.lr = 4, 4, 1e-3
    before = evaluate(FakeEnv(num_envs=4, seed=9), tr.policy, tr.norm, 8)["eval_return"]
    for _ in range(tr.cfg.num_updates):
        tr.iterate()
    after = evaluate(FakeEnv(num_envs=4, seed=9), tr.policy, tr.norm, 8)["eval_return"]
    assert after > before + 5, (before, after)


class RecordingEnv(FakeEnv):
    """FakeEnv that keeps what each step returned, for an oracle of the rollout's bookkeeping."""

    EPISODE = 20  # episodes end inside a 64-step rollout

    def __init__(self, **kw):
        super().__init__(**kw)
        self.record: list[tuple] = []

    def step(self, actions):
        obs, reward, term, trunc, info = super().step(actions)
        final = info["final_obs"].copy() if "final_obs" in info else None
        self.record.append((reward.copy(), term.copy(), trunc.copy(), final, info["eval_return_term"].copy()))
        return obs, reward, term, trunc, info


def test_rollout_rewards_and_episodes_match_a_step_by_step_oracle():
    """Scaling, truncation bootstraps and episode sums are done after the rollout's last step:
    they must equal doing them at every step, as written here from their definitions. Only a
    truncated episode is bootstrapped with gamma * V(final obs); a terminated one is not.
    (Statistics frozen during the rollout: with per-step ones the final observations are
    normalised with the rollout's last statistics, a difference of one rollout's updates.)"""
    tr = _trainer(6, obs_norm_update="rollout")
    tr.env = env = RecordingEnv(num_envs=4, seed=6)
    tr.iterate()  # the scaler and the normaliser have history
    env.record.clear()
    norm = RunningNorm.from_state_dict(tr.norm.state_dict())  # frozen during the rollout
    ret, var, count = tr.scaler.ret.copy(), float(tr.scaler.stats.var[0]), float(tr.scaler.stats.count[0])
    mean = float(tr.scaler.stats.mean[0])
    ep_ret, ep_len = tr.ep_return.copy(), tr.ep_len.copy()
    rollout, episodes = tr.collect()

    gamma, expected, expected_returns, expected_lengths = tr.cfg.gamma, [], [], []
    for reward, term, trunc, final, _ in env.record:
        done = term | trunc
        ret = ret * gamma + reward
        n, b_mean, b_var = len(ret), ret.mean(), ret.var()
        delta, tot = b_mean - mean, count + n
        mean, var = mean + delta * n / tot, (var * count + b_var * n + delta**2 * count * n / tot) / tot
        count = tot
        ret[done] = 0.0
        r = torch.as_tensor(reward / np.sqrt(var + 1e-8), dtype=torch.float32)
        if trunc.any():
            with torch.no_grad():
                v = tr.policy.value(norm(torch.as_tensor(final)))
            r[trunc & ~term] += gamma * v[trunc & ~term]
        expected.append(r)
        ep_ret, ep_len = ep_ret + reward, ep_len + 1
        expected_returns += [float(ep_ret[i]) for i in np.flatnonzero(done)]
        expected_lengths += [int(ep_len[i]) for i in np.flatnonzero(done)]
        ep_ret[done], ep_len[done] = 0.0, 0
    terms = np.stack([rec[1] for rec in env.record])
    truncs = np.stack([rec[2] for rec in env.record])
    assert terms.any() and truncs.any(), "the rollout must contain terminations and truncations"
    assert not (terms & truncs).any()
    assert torch.allclose(rollout["rewards"], torch.stack(expected), rtol=1e-5, atol=1e-6)
    assert episodes["return"] == pytest.approx(expected_returns, rel=1e-12)
    assert episodes["length"] == expected_lengths
    assert 20 in expected_lengths and min(expected_lengths) < 20  # truncated and terminated ones
    assert rollout["dones"].sum() == len(expected_returns) == terms.sum() + truncs.sum()


def test_gaussian_log_prob_and_its_gradient_match_the_formula():
    gen = torch.Generator().manual_seed(0)
    actions = torch.randn(2, 5, 3, generator=gen, dtype=torch.double, requires_grad=True)
    mean = torch.randn(2, 5, 3, generator=gen, dtype=torch.double, requires_grad=True)
    log_std = torch.randn(3, generator=gen, dtype=torch.double, requires_grad=True)
    assert torch.autograd.gradcheck(gaussian_log_prob, (actions, mean, log_std))
    z = (actions - mean) / log_std.exp()
    formula = (-0.5 * z**2 - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)
    assert torch.allclose(gaussian_log_prob(actions, mean, log_std), formula)
    dist = torch.distributions.Normal(mean, log_std.exp())
    assert torch.allclose(gaussian_log_prob(actions, mean, log_std), dist.log_prob(actions).sum(-1))


def test_advantages_are_normalised_per_minibatch():
    adv = torch.randn(4 * 16 + 3, generator=torch.Generator().manual_seed(1)) * 5 + 2
    expected = [(a - a.mean()) / (a.std() + 1e-8) for a in adv[:64].split(16)]
    normalize_advantages(adv, 4)
    assert torch.allclose(adv[:64], torch.cat(expected), atol=1e-6)


def _mlp(seed: int):
    torch.manual_seed(seed)
    return build_policy(PolicyConfig(kind="mlp", obs_dim=6, act_dim=2, hidden=(8, 8)))


def _loss(policy, x):
    return policy.action_mean(x).pow(2).sum() + policy.value(x).sum() + policy.log_std.sum()


def test_flat_parameters_train_like_per_tensor_adam():
    x = torch.randn(16, 6, generator=torch.Generator().manual_seed(0))
    plain, flat_policy = _mlp(0), _mlp(1)
    flat_policy.load_state_dict(plain.state_dict())
    opt = torch.optim.Adam(plain.parameters(), lr=1e-2, eps=1e-5)
    flat = FlatParameters(list(flat_policy.parameters()))
    flat_opt = torch.optim.Adam([flat.data], lr=1e-2, eps=1e-5)
    for _ in range(3):  # the same steps each way, from the same parameters
        opt.zero_grad()
        _loss(plain, x).backward()
        norm = torch.nn.utils.clip_grad_norm_(list(plain.parameters()), 0.5)
        opt.step()
        flat.grad.zero_()
        _loss(flat_policy, x).backward()
        assert torch.allclose(flat.clip_grad_norm(0.5), norm)
        flat_opt.step()
    for p, q in zip(plain.parameters(), flat_policy.parameters(), strict=True):
        assert torch.allclose(p, q, atol=1e-6)
        assert q.grad is not None and q.grad.data_ptr() != p.grad.data_ptr()
    # the parameters are views of the flat tensor: one write reaches them all
    flat.data.zero_()
    assert all(not p.detach().any() for p in flat_policy.parameters())


def test_an_update_refuses_parameters_cut_off_from_the_flat_tensor():
    tr = _trainer(7)
    tr.iterate()
    tr.policy.zero_grad()  # set_to_none: the gradients would no longer reach Adam
    with pytest.raises(RuntimeError, match="zero_grad"):
        tr.iterate()


def test_per_step_statistics_normalise_each_observation_with_itself_taken_in():
    # obs_norm_update="step" (the reference's VecNormalize): step t's observation is normalised
    # by statistics over the reset observations and every observation up to and including it.
    tr = _trainer(6, obs_norm_update="step")
    tr._reset()
    oracle = RunningNorm(tr.env.obs_dim)
    oracle.update(tr.obs)
    rollout, _ = tr.collect()
    raw = tr._raw["obs"]  # [T, N, D], as the env gave them
    for t in range(raw.shape[0]):
        if t > 0:
            oracle.update(raw[t])
        expected = oracle(torch.from_numpy(raw[t]))
        assert torch.allclose(rollout["obs"][t], expected, atol=1e-5), t
    oracle.update(tr.obs)  # the rollout's last observation is taken in too
    assert np.allclose(tr.norm.mean, oracle.mean) and np.allclose(tr.norm.var, oracle.var)
    with pytest.raises(ValueError, match="obs_norm_update must be one of"):
        _trainer(6, obs_norm_update="episode")


def _numpy_update(norm: RunningNorm, x: np.ndarray) -> None:
    """RunningNorm.update as it was before its merge was compiled: numpy expressions."""
    n = x.shape[0]
    b_mean, b_var = _column_moments(x)
    delta, tot = b_mean - norm.mean, norm.count + n
    new_mean = norm.mean + delta * n / tot
    m2 = norm.var * norm.count + b_var * n + delta**2 * norm.count * n / tot
    m = norm.update_mask
    norm.mean[m], norm.var[m], norm.count[m] = new_mean[m], (m2 / tot)[m], tot[m]


def test_compiled_statistics_merge_equals_the_numpy_formulas_to_the_bit():
    rng = np.random.default_rng(0)
    fast, slow = RunningNorm(7), RunningNorm(7)
    for norm in (fast, slow):
        norm.update_mask[[1, 4]] = False  # frozen columns (a transfer's module inputs) stay put
    normalize = fast.rollout_normalizer()  # made once: it reads the statistics update writes
    for step in range(200):
        x = (rng.normal(size=(int(rng.integers(1, 33)), 7)) * [1, 5, 0.1, 100, 1, 3, 1e-3]).astype(np.float32)
        fast.update(x)
        _numpy_update(slow, x)
        slow._cache = None
        raw, out = np.empty_like(x), np.empty_like(x)
        normalize(x, raw, out)
        expected = slow(torch.from_numpy(x)).numpy()
        assert np.array_equal(out, expected) and np.array_equal(
            fast(torch.from_numpy(x)).numpy(), expected
        ), step
    for key in ("mean", "var", "count"):
        assert np.array_equal(getattr(fast, key), getattr(slow, key)), key
    assert fast.count[1] == fast.count[4] == 1e-4 and fast.mean[1] == 0.0


def test_a_run_configured_before_per_step_statistics_resumes_per_rollout():
    old = PPOConfig(total_steps=256, num_envs=4, num_steps=64).to_dict()
    del old["obs_norm_update"]  # a config.yaml written before the setting existed
    assert PPOConfig.from_dict(old).obs_norm_update == "rollout"
    assert PPOConfig().obs_norm_update == "step"  # the reference's, for new runs


def test_target_kl_ends_the_update_at_the_first_minibatch_past_it():
    """The first minibatch's ratio is exactly 1 (KL 0), so it always steps; with a limit no KL
    stays under, the second ends the update before its own step: one Adam step in all."""
    stopped, full = _trainer(5, target_kl=1e-12), _trainer(5)
    before = stopped.flat.data.clone()
    out = stopped.iterate()
    assert out["adam_steps"] == 1 and "adam_steps" not in full.iterate()
    assert float(stopped.opt.state[stopped.flat.data]["step"]) == 1
    assert not torch.equal(before, stopped.flat.data)
    assert float(full.opt.state[full.flat.data]["step"]) == 2 * 4


def test_a_target_kl_no_minibatch_reaches_leaves_the_update_as_it_was():
    loose, plain = _trainer(6, kind="modular", target_kl=1e9), _trainer(6, kind="modular")
    a, b = loose.iterate(), plain.iterate()
    assert a["adam_steps"] == 2 * 4  # epochs x minibatches
    timings = ("steps_per_s", "collect_s", "update_s")
    assert {k: a[k] for k in b if k not in timings} == {k: v for k, v in b.items() if k not in timings}
    for p, q in zip(loose.policy.parameters(), plain.policy.parameters(), strict=True):
        assert torch.equal(p, q)


@pytest.mark.parametrize("bad", [0.0, -0.01, float("nan"), float("inf")])
def test_target_kl_must_be_a_positive_number(bad):
    with pytest.raises(ValueError, match="target_kl"):
        PPOConfig(target_kl=bad)
