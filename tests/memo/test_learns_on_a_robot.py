"""PPO learns to walk: a real generated robot (centipede-4) on the real batched env.

Standing still scores 0.2 x 128 = 25.6 (the two orientation terms, no forward velocity); the
seeded run below reached ~110 on this machine, so the threshold leaves room for float drift
across CPUs while a broken PPO (no learning) cannot pass it.
"""

from pathlib import Path

from typer.testing import CliRunner

from memo.cli import app
from memo.evaluate import evaluate_run

ROOT = Path(__file__).resolve().parents[2]
STANDING_STILL = 0.2 * 128


def test_ppo_learns_to_walk(tmp_path):
    run = tmp_path / "c4"
    args = ["train", str(ROOT / "robots/centipede-4.yaml"), "--task", "locomotion-frozen", "--policy", "mlp"]
    args += ["--steps", "163840", "--num-envs", "8", "--num-steps", "256", "--minibatches", "4"]
    result = CliRunner().invoke(app, [*args, "--seed", "0", "--out", str(run), "--quiet"])
    assert result.exit_code == 0, result.output
    walked = evaluate_run(run, episodes=8)["eval_return"]
    assert walked > 2 * STANDING_STILL, f"eval return {walked:.1f}: PPO did not learn to move forward"
