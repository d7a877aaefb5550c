import numpy as np
import pytest
import torch
from fake_env import FakeEnv

from memo.networks import PolicyConfig, build_policy
from memo.ppo import PPO, STAT_NAMES, PPOConfig, compute_gae, evaluate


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
        partition=env.partition.to_dict(),
        structure=s.to_dict(),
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
