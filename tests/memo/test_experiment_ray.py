"""`memo experiment run` end to end through Ray at a tiny scale, and kill -> rerun -> same table.

Ray keeps a session_* folder (logs, sockets, spilled objects) for every cluster it starts, in
/tmp/ray by default, and never removes it. Here every run's Ray uses one temp folder of this
module's (Ray reads RAY_TMPDIR), removed at the end; each test checks it left nothing in the
default folder.
"""

import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SPEC = """\
name: tiny
train_robot: {robots}/centipede-4.yaml
transfer_robots: [{robots}/centipede-6.yaml]
task: locomotion-frozen
methods: [memo, rl-mlp]
seeds: [0, 1]
scales:
  smoke: {{expert_steps: 1024, imitation_iterations: 2, transfer_steps: 1536, num_envs: 4, rollout_steps: 64,
          minibatches: 2, imitation_steps: 32, validation_episodes: 2}}
"""


def _default_ray_dir() -> Path:
    """Where Ray puts its sessions when told nothing (ray._common.utils.get_default_ray_temp_dir)."""
    return Path(os.environ.get("RAY_TMPDIR") or os.environ.get("TMPDIR") or "/tmp") / "ray"


DEFAULT_RAY_DIR = _default_ray_dir()  # read before the fixture below sets RAY_TMPDIR
DRIVERS: list[int] = []  # the pid of every `memo` started here: Ray names a session after it
# Sessions in the default folder before this module ran: not ours even when a pid in their name
# matches one of DRIVERS (pids are reused; a machine may keep an old session whose driver had ours).
EARLIER_SESSIONS: set[Path] = set()


@pytest.fixture(scope="module", autouse=True)
def ray_temp_dir():
    """This module's Ray temp folder, removed at the end. Short and under /tmp: Ray's socket
    paths inside it must fit in 107 bytes, which a pytest tmp_path need not."""
    folder = Path(tempfile.mkdtemp(prefix="memo-ray-", dir="/tmp"))
    EARLIER_SESSIONS.update(DEFAULT_RAY_DIR.glob("session_*"))
    with pytest.MonkeyPatch.context() as m:
        m.setenv("RAY_TMPDIR", str(folder))
        yield folder
    try:
        _wait_for_no_processes(str(folder))  # nothing of Ray's still writing there
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    assert not folder.exists()


def assert_ray_left_nothing_behind(ray_dir: Path) -> None:
    """Every session of this module's runs is in `ray_dir` (which the fixture removes), none in
    the default folder. (Sessions there of other processes, e.g. experiments running beside the
    tests, are not ours: a session's name ends with the pid of the driver that started it, and
    one there before this module started is not ours whatever its pid.)"""
    new = set(DEFAULT_RAY_DIR.glob("session_*")) - EARLIER_SESSIONS
    sessions = [(p, re.fullmatch(r"session_.*_(\d+)", p.name)) for p in sorted(new)]
    ours = [p for p, m in sessions if m and int(m.group(1)) in DRIVERS]
    assert not ours, f"Ray sessions left in {DEFAULT_RAY_DIR}: {ours}"
    assert list((ray_dir / "ray").glob("session_2*")), f"Ray did not use {ray_dir}"


def _memo(*args, cwd, **kw):
    env = {**os.environ, "RAY_AUTH_MODE": "disabled", "RAY_USAGE_STATS_ENABLED": "0"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "memo.cli", *args],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        **kw,
    )
    DRIVERS.append(proc.pid)
    return proc


def _run(spec, root, cwd):
    proc = _memo(
        "experiment", "run", str(spec), "--scale", "smoke", "--root", str(root), "--num-cpus", "2", cwd=cwd
    )
    out, _ = proc.communicate(timeout=600)
    assert proc.returncode == 0, out
    return out


def _report(spec, root, cwd) -> str:
    proc = _memo("experiment", "report", str(spec), "--scale", "smoke", "--root", str(root), cwd=cwd)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 0, out
    text = (root / "report" / "REPORT.md").read_text()
    # Wall time and the command line differ between runs; the results must not.
    return "\n".join(line for line in text.splitlines() if not line.startswith(("Wall time", "Made by")))


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    work = tmp_path_factory.mktemp("experiment")
    spec = work / "tiny.yaml"
    spec.write_text(SPEC.format(robots=ROOT / "robots"))
    return work, spec


@pytest.fixture(scope="module")
def uninterrupted(tiny):
    work, spec = tiny
    root = work / "uninterrupted"
    out = _run(spec, root, work)
    return root, out


def test_smoke_runs_every_job_through_ray_and_reports(tiny, uninterrupted, ray_temp_dir):
    work, spec = tiny
    root, out = uninterrupted
    assert "8 jobs run, 0 reused" in out
    for method in ("memo", "rl-mlp"):
        for seed in (0, 1):
            assert (root / "transfer" / "centipede-6" / method / f"seed{seed}" / "metrics.csv").is_file()
    table = _report(spec, root, work)
    assert "| memo |" in table and "| rl-mlp |" in table and (root / "report" / "centipede-6.png").is_file()
    again = _run(spec, root, work)  # a finished experiment is reused, nothing recomputed
    assert "0 jobs run, 8 reused" in again
    assert_ray_left_nothing_behind(ray_temp_dir)


def _kill_when_a_transfer_is_half_done(proc, root: Path, timeout: float = 300) -> None:
    target = root / "transfer" / "centipede-6" / "memo" / "seed0"
    deadline = time.time() + timeout
    while time.time() < deadline:
        done = (target / "experiment-job.json").exists()
        if (target / "checkpoints" / "latest.pt").exists() and not done:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            return
        assert proc.poll() is None, "experiment finished before it could be interrupted"
        time.sleep(0.05)
    raise AssertionError("no transfer checkpoint appeared in time")


def _wait_for_no_processes(mark: str, timeout: float = 30) -> None:
    """Wait until no process has `mark` on its command line; AssertionError after `timeout`."""
    deadline = time.time() + timeout
    while time.time() < deadline:
        ps = subprocess.run(["ps", "-eo", "args"], capture_output=True, text=True).stdout
        if mark not in ps:
            return
        time.sleep(0.5)
    raise AssertionError(f"processes still running for {mark}")


def _wait_for_no_jobs(root: Path, timeout: float = 30) -> None:
    """Killing the experiment must take its jobs with it (nothing left writing into runs)."""
    _wait_for_no_processes(str(root), timeout)


def _kept_by_the_repository(root: Path, work: Path) -> Path:
    """`root` as a clone of the repository gets it back: committed under experiments/runs/'s
    .gitignore (applied by git itself), then cloned elsewhere. A machine here does not outlive
    its session, so the matrix's runs, interrupted ones too, travel between sessions this way."""
    repo, clone = work / "repo", work / "clone"
    shutil.copytree(root, repo / root.name)
    shutil.copy(ROOT / "experiments" / "runs" / ".gitignore", repo / ".gitignore")
    git = ["git", "-c", "user.name=test", "-c", "user.email=test@example.invalid", "-C", str(repo)]
    for args in (["init", "-q"], ["add", "-A"], ["commit", "-qm", "runs"]):
        subprocess.run([*git, *args], check=True, capture_output=True)
    subprocess.run(["git", "clone", "-q", str(repo), str(clone)], check=True, capture_output=True)
    kept = clone / root.name
    assert list(root.rglob("tb/*")) and not list(kept.rglob("tb/*")), "the .gitignore kept TensorBoard logs"
    assert list(root.rglob("step_*.pt")) and not list(kept.rglob("step_*.pt")), (
        "it kept milestone checkpoints"
    )
    assert {p.relative_to(root) for p in root.rglob("latest.pt")} == {
        p.relative_to(kept) for p in kept.rglob("latest.pt")
    }
    return kept


def test_killed_experiment_resumes_to_the_same_table(tiny, uninterrupted, ray_temp_dir):
    """Killed mid-transfer, passed through the repository as the matrix's runs are between
    sessions (only what experiments/runs/.gitignore keeps, in another folder), then resumed."""
    work, spec = tiny
    root = work / "interrupted"
    proc = _memo(
        "experiment",
        "run",
        str(spec),
        "--scale",
        "smoke",
        "--root",
        str(root),
        "--num-cpus",
        "2",
        cwd=work,
        start_new_session=True,
    )
    _kill_when_a_transfer_is_half_done(proc, root)
    _wait_for_no_jobs(root)
    root = _kept_by_the_repository(root, work)
    out = _run(spec, root, work)
    ran, reused = map(int, re.search(r"(\d+) jobs run, (\d+) reused", out).groups())
    # each seed: expert, imitation, two transfers; finished jobs reused, the rest resumed or started
    assert reused >= 1 and ran + reused == 8
    assert _report(spec, root, work) == _report(spec, uninterrupted[0], work)
    assert_ray_left_nothing_behind(ray_temp_dir)


MATRIX = """\
stages:
  - {title: "tiny-8's MeMo first", specs: [tiny-8.yaml], methods: [memo]}
  - {title: everything, specs: [tiny.yaml, tiny-8.yaml], order: method}
"""


def test_a_matrix_runs_its_stages_in_one_ray_session_sharing_their_pretraining(tmp_path, ray_temp_dir):
    """`memo experiment matrix FILE --runs DIR`: one Ray session for both stages and specs; tiny-8
    reuses tiny's pretraining (pretraining_from), which runs once although both stages need it;
    each spec gets its summary in its own root, the overview is written in DIR."""
    a = tmp_path / "tiny.yaml"
    a.write_text(SPEC.format(robots=ROOT / "robots").replace("seeds: [0, 1]", "seeds: [0]"))
    b = tmp_path / "tiny-8.yaml"
    b.write_text(
        a.read_text()
        .replace("name: tiny", "name: tiny-8")
        .replace("centipede-6.yaml]", "centipede-8.yaml]\npretraining_from: tiny.yaml")
    )
    (tmp_path / "matrix.yaml").write_text(MATRIX)
    runs = tmp_path / "runs"  # given relative: the shared pretraining's folder is absolute, still one job
    proc = _memo("experiment", "matrix", str(tmp_path / "matrix.yaml"), "--scale", "smoke", "--runs", "runs",
                 "--num-cpus", "2", cwd=tmp_path)  # fmt: skip
    out, _ = proc.communicate(timeout=600)
    assert proc.returncode == 0, out
    assert out.count("pretrain/seed0/expert: ok") == 1 and out.count(": ok in") == 6, out
    assert "stage 1/2: tiny-8's MeMo first" in out and "stage 2/2: everything" in out
    assert "tiny/smoke/pretrain/seed0/expert: ok" in out  # named by its run folder: names repeat across specs
    for spec, robot in (("tiny", "centipede-6"), ("tiny-8", "centipede-8")):
        root = runs / spec / "smoke"
        assert (root / "experiment-summary.json").is_file()
        for method in ("memo", "rl-mlp"):
            assert (root / "transfer" / robot / method / "seed0" / "experiment-job.json").is_file()
    assert not (runs / "tiny-8" / "smoke" / "pretrain").exists()
    assert (runs / "tiny" / "smoke" / "logs" / "pretrain__seed0__expert.log").read_text().count("$ ") == 1
    assert (runs / "OVERVIEW.md").is_file() and "tiny-8" in (runs / "OVERVIEW.md").read_text()
    assert_ray_left_nothing_behind(ray_temp_dir)
