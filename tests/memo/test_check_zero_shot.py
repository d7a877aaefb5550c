"""experiments/check_zero_shot.py on a real (tiny) transfer: its recorded command evaluated again
gives the same zero-shot, a stale zero_shot.json is told apart, and --fix writes the new one."""

import importlib.util
import json
import sys
from pathlib import Path

from typer.testing import CliRunner

from memo.cli import app

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("check_zero_shot", ROOT / "experiments/check_zero_shot.py")
check = importlib.util.module_from_spec(spec)
spec.loader.exec_module(check)


def test_the_zero_shot_again_equals_the_recorded_one_and_fix_mends_a_stale_one(
    tiny_pretrained, tmp_path, monkeypatch, capsys
):
    run = tmp_path / "run"
    args = ["transfer", "--from", str(tiny_pretrained), "--to", str(ROOT / "robots/centipede-6.yaml")]
    args += ["--steps", "512", "--num-envs", "4", "--num-steps", "64", "--minibatches", "2", "--seed", "0"]
    args += ["--out", str(run)]
    result = CliRunner().invoke(app, [*args, "--quiet"])
    assert result.exit_code == 0, result.output
    (run / "experiment-job.json").write_text(json.dumps({"args": args}))  # as the runner records it
    assert check.one_update(args, tmp_path / "x")[args.index("--steps") + 1] == "256"  # one rollout
    recorded = json.loads((run / "zero_shot.json").read_text())

    monkeypatch.setattr(sys, "argv", ["check_zero_shot.py", str(run)])
    check.main()
    assert "same" in capsys.readouterr().out

    (run / "zero_shot.json").write_text(json.dumps({**recorded, "eval_return": -1.0}))  # stale
    monkeypatch.setattr(sys, "argv", ["check_zero_shot.py", str(run), "--fix"])
    check.main()
    assert "DIFFERENT" in capsys.readouterr().out
    assert json.loads((run / "zero_shot.json").read_text()) == recorded
