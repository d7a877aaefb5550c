"""experiments/ppo_trust_region.py on a real (tiny) MeMo imitation: one row of PPO statistics
per minibatch of the first update, in order, the first one taken before any step (ratio 1)."""

import importlib.util
from pathlib import Path

import pytest
import torch

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("trust", ROOT / "experiments/ppo_trust_region.py")
trust = importlib.util.module_from_spec(spec)
spec.loader.exec_module(trust)


def test_first_update_statistics_per_minibatch(tiny_pretrained, tmp_path):
    cmd = ["transfer", "--from", str(tiny_pretrained), "--to", str(ROOT / "robots/centipede-6.yaml")]
    cmd += ["--steps", "512", "--num-envs", "4", "--num-steps", "128", "--minibatches", "4"]
    cmd += ["--seed", "0", "--quiet", "--out", str(tmp_path / "run")]
    stats = trust.first_update_stats(cmd)
    assert stats.shape == (10 * 4, 4)  # 10 epochs x 4 minibatches, STAT_NAMES
    assert stats[0, 2] == pytest.approx(0.0, abs=1e-6) and stats[0, 3] == 0  # before any step
    assert (stats[1:, 2] > 0).any()  # the update moves the policy
    assert torch.equal(trust.first_update_stats([*cmd[:-1], str(tmp_path / "again")]), stats)  # seeded


def test_the_matrix_job_commands(tmp_path):
    to = ROOT / "robots/centipede-12.yaml"
    graph = trust.job_command("nervenet", None, to, 2048, tmp_path / "run")
    assert graph[:3] == ["transfer", "--from", str(trust.PRETRAINING / "nervenet")]
    assert "--fine-tune" in graph and graph[graph.index("--normalizer") + 1] == "source"
    memo = trust.job_command("memo", None, to, 4096, tmp_path / "run")
    assert memo[2] == str(trust.IMITATION) and "--fine-tune" not in memo
    assert memo[memo.index("--normalizer") + 1] == "fresh" and memo[memo.index("--steps") + 1] == "4096"
    mlp = trust.job_command("mlp", None, to, 2048, tmp_path / "run")
    assert mlp[:4] == ["train", str(to), "--policy", "mlp"]
