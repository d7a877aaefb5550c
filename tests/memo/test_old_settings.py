"""Every faithful-MeMo setting at its old value reproduces this project's earlier behaviour:
tiny runs of train (MLP and modular), imitate and transfer equal the ones recorded with the
code before those settings existed (data/old_behaviour.json, data/record_old_behaviour.py).

The replays run the modular policy in plain torch ops (reference_forward), as that code did;
the fused module stack, which sums in another order, gives the same runs to float rounding."""

import csv
import json
from pathlib import Path

import pytest
import torch

from memo.imitation import ImitationConfig, imitate
from memo.networks import NetConfig
from memo.networks.modular import reference_forward
from memo.ppo import LEGACY_PPO, PPOConfig
from memo.train import train
from memo.transfer import TransferConfig, transfer

DATA = Path(__file__).parent / "data"
ROBOTS = Path(__file__).resolve().parents[2] / "robots"
TIMINGS = ("seconds", "steps_per_s", "collect_s", "update_s")
OLD_ENV = {"local_frame": "root"}


def _rows(run: Path) -> list[dict]:
    with open(run / "metrics.csv") as f:
        return [{k: v for k, v in r.items() if k not in TIMINGS} for r in csv.DictReader(f)]


def _old_ppo() -> PPOConfig:
    return PPOConfig(total_steps=3 * 4 * 64, num_envs=4, num_steps=64, minibatches=4, epochs=2, **LEGACY_PPO)


def _assert_rows_equal(got: list[dict], want: list[dict], rel: float = 1e-5) -> None:
    """Equal to float rounding. The recording was made on another machine, whose CPU's GEMMs
    round otherwise: on this project's 2026-12-21 machine the replays differ from it by up to
    rel 6e-6 (pg_loss, a mean of terms that nearly cancel: 1.7e-8 absolute), explained_var by
    rel 1.1e-6, approx_kl by 1.2e-9 absolute, hence rel 1e-5 and 1e-7 absolute; any change of
    behaviour moves these by orders of magnitude more."""
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):
        assert g.keys() == w.keys()
        for k in w:
            try:
                assert float(g[k]) == pytest.approx(float(w[k]), rel=rel, abs=1e-7, nan_ok=True), k
            except ValueError:  # a non-numeric column (the imitation's actor)
                assert g[k] == w[k], k


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    with reference_forward():
        return _replay(tmp_path_factory.mktemp("old"))


def _train_modular(d: Path) -> list[dict]:
    net = NetConfig(
        hidden=(16, 16), master_dim=16, module_hidden=(8, 8), master_input="global", critic_input="global"
    )
    torch.manual_seed(0)
    train(
        ROBOTS / "centipede-6.yaml",
        "locomotion-frozen",
        "modular",
        d,
        _old_ppo(),
        0,
        net,
        env_options=OLD_ENV,
        show_progress=False,
    )
    return _rows(d)


def _replay(d: Path) -> dict:
    net = NetConfig(
        hidden=(16, 16), master_dim=16, module_hidden=(8, 8), master_input="global", critic_input="global"
    )
    c6, task = ROBOTS / "centipede-6.yaml", "locomotion-frozen"
    out = {}
    out["train_modular"] = _train_modular(d / "mod")
    torch.manual_seed(0)
    train(c6, task, "mlp", d / "exp", _old_ppo(), 0, net, env_options=OLD_ENV, show_progress=False)
    out["train_mlp"] = _rows(d / "exp")
    torch.manual_seed(0)
    cfg = ImitationConfig(
        iterations=3,
        num_envs=4,
        steps_per_iter=32,
        val_episodes=2,
        batch_size=64,
        net=net,
        stochastic_rollouts=True,
        clip_labels=True,
        penalty_form="per_module",
    )
    imitate(d / "exp", d / "il", cfg, 0, show_progress=False)
    out["imitate"] = _rows(d / "il")
    torch.manual_seed(0)
    old_transfer = TransferConfig(
        log_std_mode="fixed", normalizer="pooled", master_input="global", critic_input="global"
    )
    transfer(
        d / "il",
        ROBOTS / "centipede-8.yaml",
        task,
        d / "tr",
        _old_ppo(),
        0,
        old_transfer,
        show_progress=False,
    )
    out["transfer"] = _rows(d / "tr")
    return out


@pytest.mark.parametrize("stage", ["train_modular", "train_mlp", "imitate", "transfer"])
def test_old_settings_reproduce_the_recorded_runs(replay, stage):
    recorded = json.loads((DATA / "old_behaviour.json").read_text())
    _assert_rows_equal(replay[stage], recorded[stage])


def test_the_fused_module_stack_gives_the_recorded_run_to_float_rounding(tmp_path):
    """The losses are differences of near-equal numbers (pg_loss ~1e-3, approx_kl ~1e-5), so
    rounding in the fourth decimal of a gradient shows there first (measured: 4.5e-5 and
    1.2e-4 relative by the third update; returns 2e-10)."""
    recorded = json.loads((DATA / "old_behaviour.json").read_text())
    _assert_rows_equal(_train_modular(tmp_path / "mod"), recorded["train_modular"], rel=1e-3)
