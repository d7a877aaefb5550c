"""A run killed after a checkpoint and resumed with --resume ends exactly as one never stopped.

Two ways of dying, for every stage (train, imitate, transfer): a real SIGKILL of a `memo`
subprocess at an arbitrary point after a checkpoint (mid-update, mid-write of a checkpoint or a
metrics row, ...), and (deterministic) the process dying right after its k-th checkpoint write,
simulated in-process by making the (k+1)-th write raise. (A build killed mid-write:
tests/morphogen/test_build_killed.py; an experiment killed mid-job: test_experiment_ray.py.)
"""

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from typer.testing import CliRunner

from memo.cli import app
from memo.runs import RunDir

R = "robots/centipede-4.yaml"
TINY = ["--num-envs", "2", "--num-steps", "32", "--minibatches", "2", "--epochs", "2", "--quiet"]
TIMING = {"steps_per_s", "collect_s", "update_s", "seconds"}  # wall-clock columns differ run to run
ROOT = Path(__file__).resolve().parents[2]


def run(*args):
    r = CliRunner().invoke(app, [str(a) for a in args])
    return r


def _rows(run_dir: Path) -> list[dict]:
    with (run_dir / "metrics.csv").open() as f:
        return [{k: v for k, v in r.items() if k not in TIMING} for r in csv.DictReader(f)]


def _weights(run_dir: Path) -> dict:
    return torch.load(run_dir / "checkpoints/latest.pt", weights_only=False)["policy"]


def assert_same_run(a: Path, b: Path) -> None:
    ra, rb = _rows(a), _rows(b)
    assert len(ra) == len(rb) and ra == rb
    wa, wb = _weights(a), _weights(b)
    assert wa.keys() == wb.keys()
    for k in wa:
        assert torch.equal(wa[k], wb[k]), k


class _Died(Exception):
    pass


def run_killed_after(monkeypatch, k: int, *args) -> None:
    """Run the CLI command in-process; it 'dies' when it tries to write checkpoint k + 1."""
    calls = {"n": 0}
    original = RunDir.save_checkpoint

    def save(self, state, milestone=False):
        if calls["n"] == k:
            raise _Died
        calls["n"] += 1
        original(self, state, milestone)

    with monkeypatch.context() as m:
        m.setattr(RunDir, "save_checkpoint", save)
        r = run(*args)
    assert isinstance(r.exception, _Died), r.output


@pytest.fixture(scope="module")
def modular_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("src") / "modular"
    r = run("train", R, "--policy", "modular", "--steps", 64 * 3, "--out", d, *TINY)
    assert r.exit_code == 0, r.output
    return d


def _kill_resume_and_compare(tmp_path, monkeypatch, cmd: list, kill_after: int) -> None:
    """Run cmd whole into full/, killed after `kill_after` updates into cut/, resume cut/: same run."""
    assert run(*cmd, "--out", tmp_path / "full").exit_code == 0
    run_killed_after(monkeypatch, kill_after, *cmd, "--out", tmp_path / "cut")
    r = run(*cmd, "--out", tmp_path / "cut", "--resume")
    assert r.exit_code == 0, r.output
    assert_same_run(tmp_path / "full", tmp_path / "cut")


@pytest.mark.parametrize(
    ("policy", "extra"),
    [("mlp", []), ("modular", []), ("modular", ["--master-noise", 1.0])],
    ids=["mlp", "modular", "modular-master-noise"],
)
def test_train_resume_after_death_equals_uninterrupted(tmp_path, monkeypatch, policy, extra):
    cmd = ["train", R, "--policy", policy, "--steps", 64 * 5, *extra, *TINY]
    _kill_resume_and_compare(tmp_path, monkeypatch, cmd, kill_after=2)


def test_transfer_resume_after_death_equals_uninterrupted(tmp_path, monkeypatch, modular_run):
    cmd = ["transfer", "--from", modular_run, "--to", "robots/centipede-6.yaml", "--steps", 64 * 4, *TINY]
    _kill_resume_and_compare(tmp_path, monkeypatch, cmd, kill_after=1)


@pytest.mark.parametrize("ablation", ["none", "jacobian"])
def test_imitate_resume_after_death_equals_uninterrupted(tmp_path, monkeypatch, modular_run, ablation):
    cmd = ["imitate", "--expert", modular_run, "--iterations", 4, "--steps-per-iter", 16]
    cmd += ["--num-envs", 2, "--val-episodes", 2, "--batch-size", 32, "--ablation", ablation, "--quiet"]
    _kill_resume_and_compare(tmp_path, monkeypatch, cmd, kill_after=2)
    best = [
        torch.load(d / "checkpoints/best.pt", weights_only=False)
        for d in (tmp_path / "full", tmp_path / "cut")
    ]
    assert best[0]["iteration"] == best[1]["iteration"]


def _memo(*args) -> list[str]:
    return [sys.executable, "-c", "from memo.cli import app; app()", *map(str, args)]


def _sigkill_resume_and_compare(tmp_path, cmd: list, killable) -> dict:
    """Run cmd whole into full/ and, beside it, into cut/, SIGKILLed as soon as
    `killable(cut)`: at whatever point the process has reached by then. Resume cut/ with
    --resume: the same run as full/. Returns the checkpoint the resume started from."""
    env = {**os.environ, "MEMO_THREADS": "1"}
    full = subprocess.Popen(_memo(*cmd, "--out", tmp_path / "full"), cwd=ROOT, env=env)
    cut = tmp_path / "cut"
    proc = subprocess.Popen(_memo(*cmd, "--out", cut), cwd=ROOT, env=env, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None and not killable(cut):
        time.sleep(0.005)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the run finished before it could be killed"
    start = torch.load(cut / "checkpoints/latest.pt", weights_only=False)
    resumed = subprocess.run(_memo(*cmd, "--out", cut, "--resume"), cwd=ROOT, env=env, capture_output=True)
    assert resumed.returncode == 0, resumed.stderr.decode()[-2000:]
    assert full.wait() == 0
    assert_same_run(tmp_path / "full", cut)
    return start


def _rows_logged(n: int):
    def killable(run_dir: Path) -> bool:
        csv_path = run_dir / "metrics.csv"
        return csv_path.is_file() and len(csv_path.read_text().splitlines()) >= n + 1

    return killable


def _checkpointed(run_dir: Path) -> bool:
    return (run_dir / "checkpoints/latest.pt").is_file()  # written whole, then renamed


def test_train_resume_after_sigkill_equals_uninterrupted(tmp_path):
    """A real kill: SIGKILL at whatever point the process reached after its 3rd metrics row."""
    cmd = ["train", R, "--steps", 64 * 16, *TINY]
    start = _sigkill_resume_and_compare(tmp_path, cmd, _rows_logged(3))
    assert 2 <= start["update_idx"] < 16  # 3 rows logged: checkpoint 2 at least


def test_imitate_resume_after_sigkill_equals_uninterrupted(tmp_path, modular_run):
    """SIGKILL at whatever point `memo imitate` reached after its first checkpoint."""
    cmd = ["imitate", "--expert", modular_run, "--iterations", 6, "--steps-per-iter", 16]
    cmd += ["--num-envs", 2, "--val-episodes", 2, "--batch-size", 32, "--quiet"]
    start = _sigkill_resume_and_compare(tmp_path, cmd, _checkpointed)
    assert 1 <= start["iteration"] < 6
    best = [torch.load(tmp_path / d / "checkpoints/best.pt", weights_only=False) for d in ("full", "cut")]
    assert best[0]["iteration"] == best[1]["iteration"]


def test_transfer_resume_after_sigkill_equals_uninterrupted(tmp_path, modular_run):
    """SIGKILL at whatever point `memo transfer` reached after its first checkpoint."""
    cmd = ["transfer", "--from", modular_run, "--to", "robots/centipede-6.yaml", "--steps", 64 * 6, *TINY]
    start = _sigkill_resume_and_compare(tmp_path, cmd, _checkpointed)
    assert 1 <= start["update_idx"] < 6


def test_a_finished_imitation_drops_its_dagger_data_and_its_resume_changes_nothing(tmp_path, modular_run):
    """RUN/dagger/ exists for --resume only: gone once the last checkpoint is written (kept with
    --keep-dagger-data), and resuming the finished run neither needs it nor changes the run."""
    cmd = ["imitate", "--expert", modular_run, "--iterations", 2, "--steps-per-iter", 16]
    cmd += ["--num-envs", 2, "--val-episodes", 2, "--batch-size", 32, "--quiet"]
    dropped, kept = tmp_path / "dropped", tmp_path / "kept"
    assert run(*cmd, "--out", dropped).exit_code == 0
    assert not (dropped / "dagger").exists()
    rows, weights = _rows(dropped), _weights(dropped)
    r = run(*cmd, "--out", dropped, "--resume")
    assert r.exit_code == 0, r.output
    assert _rows(dropped) == rows
    assert all(torch.equal(weights[k], v) for k, v in _weights(dropped).items())
    assert run(*cmd, "--keep-dagger-data", "--out", kept).exit_code == 0
    assert sorted(p.name for p in (kept / "dagger").iterdir()) == ["iter_0000.pt", "iter_0001.pt"]
    assert _rows(kept) == rows
