"""The reference pipeline on real robots at tiny budgets: DAgger distils a competent policy
(lower validation NLL, the student's return moves toward its teacher's), the transfer learns
its log-std from -1.0 with a fresh normaliser, and a modular policy learns by PPO.

The teacher is the shipped pretrained/centipede-6 modular policy (it walks: ~300 return), so
no expert has to be trained here."""

import csv
from pathlib import Path

import numpy as np
import pytest
import torch

from memo.envs import load_robot, make_env
from memo.evaluate import evaluate_run
from memo.imitation import ImitationConfig, imitate
from memo.networks import NetConfig, load_policy
from memo.ppo import PPOConfig
from memo.train import train
from memo.transfer import TransferConfig, transfer

ROOT = Path(__file__).resolve().parents[2]
TEACHER = ROOT / "pretrained" / "centipede-6"


def _metrics(run: Path) -> list[dict]:
    with open(run / "metrics.csv") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def dagger(tmp_path_factory):
    out = tmp_path_factory.mktemp("dagger") / "il"
    torch.manual_seed(0)
    cfg = ImitationConfig(iterations=6, num_envs=4, steps_per_iter=128, val_episodes=4, batch_size=256)
    imitate(TEACHER, out, cfg, seed=0, show_progress=False)
    return out


def test_dagger_lowers_the_validation_nll(dagger):
    rows = _metrics(dagger)
    first, best = float(rows[0]["val_nll"]), float(rows[-1]["best_val_nll"])
    assert best < first - 5, (first, best)
    assert [r["actor"] for r in rows] == ["expert"] + ["student"] * 5  # deterministic student after it


def test_dagger_moves_the_students_return_toward_the_teachers(dagger, tmp_path):
    teacher = evaluate_run(TEACHER, episodes=4)["eval_return"]
    student = evaluate_run(dagger, episodes=4)["eval_return"]
    untrained = tmp_path / "untrained"
    torch.manual_seed(0)
    imitate(
        TEACHER,
        untrained,
        ImitationConfig(iterations=1, num_envs=4, steps_per_iter=8, val_episodes=1, lr=1e-12),
        0,
        show_progress=False,
    )
    before = evaluate_run(untrained, episodes=4)["eval_return"]
    assert abs(teacher - student) < abs(teacher - before), (before, student, teacher)


def test_transfer_learns_its_log_std_from_minus_one_with_a_fresh_normalizer(dagger, tmp_path):
    ppo = PPOConfig(total_steps=2 * 4 * 64, num_envs=4, num_steps=64, minibatches=4, epochs=2)
    torch.manual_seed(0)
    run = transfer(
        dagger,
        ROOT / "robots/centipede-8.yaml",
        "locomotion-frozen",
        tmp_path / "t",
        ppo,
        0,
        show_progress=False,
    )
    policy, ckpt = load_policy(run.path / "checkpoints" / "latest.pt")
    log_std = policy.log_std.detach()
    assert not torch.allclose(log_std, torch.full_like(log_std, -1.0))  # learned
    assert (log_std - -1.0).abs().max() < 0.1  # from -1.0, two small updates away
    norm = ckpt["normalizer"]
    seen = 4 + 2 * 4 * 64  # the reset's observations, then both rollouts'
    np.testing.assert_allclose(norm["count"], seen, rtol=1e-3)  # every dimension counted from scratch
    fixed = transfer(
        dagger,
        ROOT / "robots/centipede-8.yaml",
        "locomotion-frozen",
        tmp_path / "fixed",
        ppo,
        0,
        TransferConfig(log_std_mode="fixed"),
        show_progress=False,
    )
    fixed_policy, _ = load_policy(fixed.path / "checkpoints" / "latest.pt")
    assert torch.equal(fixed_policy.log_std.detach(), torch.full_like(log_std, -1.0))


def test_a_modular_policy_learns_on_a_real_robot(tmp_path):
    """RL (Modular): PPO of the modular policy (reference settings) on centipede-4 walks.
    Standing still scores 0.2 x 128 = 25.6 (the orientation terms alone)."""
    ppo = PPOConfig(total_steps=60 * 8 * 128, num_envs=8, num_steps=128, minibatches=4, epochs=5, lr=1e-3)
    torch.manual_seed(0)
    run = train(
        ROOT / "robots/centipede-4.yaml",
        "locomotion-frozen",
        "modular",
        tmp_path / "m",
        ppo,
        0,
        NetConfig(master_dim=32),
        show_progress=False,
    )
    walked = evaluate_run(run.path, episodes=8)["eval_return"]
    assert walked > 1.5 * 0.2 * 128, f"eval return {walked:.1f}: the modular policy did not learn to move"


def test_a_format_1_run_is_read_with_its_earlier_meanings(tmp_path):
    """Runs written before the reference settings (format 1; tests/fixtures/format1-worm-6 is
    the worm-6 run shipped in pretrained/ until 2026-12-15): their master and critic read the
    global part and their observations are root-frame."""
    from memo.runs import RunDir

    old = ROOT / "tests" / "fixtures" / "format1-worm-6"
    policy, _ = load_policy(old / "checkpoints" / "best.pt")
    config = RunDir(old).read_config()
    assert "format" not in (old / "checkpoints" / "policy.json").read_text()
    assert policy.cfg.master_input == "global" and config["env_options"]["local_frame"] == "root"
    robot = load_robot(ROOT / "robots/worm-6.yaml")
    env = make_env(robot, "locomotion-frozen", 2, 0, config["env_options"])
    assert policy.cfg.obs_dim == env.obs_dim
