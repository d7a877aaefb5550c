"""experiments/ppo_precision.py on a real (tiny) MeMo imitation: the float32 replica repeats the
job's own update bit for bit (so the float64 one differs by its precision only), and the default
dtype is float32 again afterwards."""

import importlib.util
import math
from pathlib import Path

import torch

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("precision", ROOT / "experiments/ppo_precision.py")
precision = importlib.util.module_from_spec(spec)
spec.loader.exec_module(precision)


def test_each_update_against_its_float64_and_float32_replicas(tiny_pretrained, tmp_path):
    cmd = ["transfer", "--from", str(tiny_pretrained), "--to", str(ROOT / "robots/centipede-6.yaml")]
    cmd += ["--steps", "1024", "--num-envs", "4", "--num-steps", "128", "--minibatches", "4"]
    cmd += ["--seed", "0", "--quiet", "--out", str(tmp_path / "run")]
    rows = precision.compare_updates(cmd, updates=2)
    assert len(rows) == 2
    for r in rows:
        assert r["control"] == 0.0  # the replica is the job's update, not an approximation of it
        assert r["size"] > 0 and math.isfinite(r["gap"]) and math.isfinite(r["kl64"])
        assert r["reshuffled"] > 0  # other minibatches: another update
    assert torch.get_default_dtype() == torch.float32
    unclipped = precision.compare_updates([*cmd[:-1], str(tmp_path / "again")], 1, {"clip": 1e9})
    assert math.isnan(unclipped[0]["control"])  # the replicas' settings differ from the job's
    assert unclipped[0]["size"] != rows[0]["size"]
