"""memo.experiments.storage: a run is done only once wholly pushed, and a pull checks what it reads.

The guarantee the cluster runner relies on (tests/memo/test_cluster.py runs it end to end): a
push interrupted anywhere (an exception, a SIGKILL of the pushing process) leaves no done
marker, so a job that needs that run refuses to start instead of reading half of it; a blob
damaged in storage is refused by the pull, which leaves the destination as it was.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from memo.errors import RunError
from memo.experiments import runner
from memo.experiments.plan import Job
from memo.experiments.runner import _relocate, run_stored_job, stored_status
from memo.experiments.storage import PULLED, CheckpointPusher, Storage

ROOT = Path(__file__).resolve().parents[2]


def _run_dir(path: Path, n: int = 5, size: int = 1000, tag: str = "a") -> Path:
    (path / "checkpoints").mkdir(parents=True, exist_ok=True)
    (path / "checkpoints" / "latest.pt").write_bytes(tag.encode() * size)
    (path / "config.yaml").write_text(f"seed: 0 # {tag}\n")
    for i in range(n):
        (path / "dagger" / f"iter_{i:04d}.pt").parent.mkdir(exist_ok=True)
        (path / "dagger" / f"iter_{i:04d}.pt").write_bytes(f"{tag}{i}".encode() * size)
    return path


def _contents(path: Path) -> dict[str, bytes]:
    return {
        p.relative_to(path).as_posix(): p.read_bytes()
        for p in path.rglob("*")
        if p.is_file() and p.name not in (PULLED, "experiment-job.json")
    }


def test_push_then_marker_then_pull_round_trip(tmp_path):
    storage = Storage(tmp_path / "store")
    run = _run_dir(tmp_path / "run")
    assert storage.done("pretrain/seed0/expert") is None
    files = storage.push("pretrain/seed0/expert", run)
    assert storage.done("pretrain/seed0/expert") is None  # pushed is not done: the marker comes last
    storage.mark_done("pretrain/seed0/expert", files, {"name": "pretrain/seed0/expert", "ok": True})
    dest = tmp_path / "node-b" / "pretrain" / "seed0" / "expert"
    storage.pull_done("pretrain/seed0/expert", dest)
    assert _contents(dest) == _contents(run)
    assert (dest / "experiment-job.json").is_file()  # the report reads the commit from it


def test_an_interrupted_push_is_not_done_and_the_last_snapshot_still_holds(tmp_path, monkeypatch):
    storage = Storage(tmp_path / "store")
    first = storage.push("job", _run_dir(tmp_path / "run", tag="a"))
    _run_dir(tmp_path / "run", tag="b")  # the run moved on; its next push dies half-way
    real, calls = Storage.put_bytes, {"n": 0}

    def dying_put(self, key, data):
        calls["n"] += 1
        if calls["n"] == 3:
            raise ConnectionError("node lost mid-push")
        real(self, key, data)

    monkeypatch.setattr(Storage, "put_bytes", dying_put)
    with pytest.raises(ConnectionError):
        storage.push("job", tmp_path / "run")
    monkeypatch.setattr(Storage, "put_bytes", real)
    assert storage.done("job") is None
    with pytest.raises(RunError, match="not done"):
        storage.pull_done("job", tmp_path / "reader")
    assert not (tmp_path / "reader").exists()
    assert storage.checkpoint("job")["files"] == first  # the list still names the old, whole snapshot
    storage.pull("job", first, tmp_path / "resumer")
    assert (tmp_path / "resumer" / "checkpoints" / "latest.pt").read_bytes() == b"a" * 1000


_SLOW_PUSH = """
import sys, time
from pathlib import Path
from memo.experiments.storage import Storage
real = Storage.put_bytes
def slow(self, key, data):
    real(self, key, data)
    print("put", key, flush=True)
    time.sleep(0.2)
Storage.put_bytes = slow
s = Storage(sys.argv[1])
s.mark_done("job", s.push("job", Path(sys.argv[2])), {"name": "job"})
"""


def test_a_push_killed_mid_way_is_not_taken_as_done(tmp_path):
    """SIGKILL of the pushing process between two uploads: no marker, the job is not done."""
    run = _run_dir(tmp_path / "run", n=20)
    store = tmp_path / "store"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-c", _SLOW_PUSH, str(store), str(run)], stdout=subprocess.PIPE, text=True, env=env
    )
    for _ in range(5):  # a few blobs are up
        assert proc.stdout.readline().startswith("put ")
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    storage = Storage(store)
    assert list((store / "runs" / "job" / "blobs").iterdir())
    assert storage.done("job") is None and storage.checkpoint("job") is None
    assert stored_status(storage, Job("job", ())) == "new"
    with pytest.raises(RunError, match="not done"):
        storage.pull_done("job", tmp_path / "reader")


def test_a_damaged_blob_is_refused_and_the_destination_kept(tmp_path):
    storage = Storage(tmp_path / "store")
    files = storage.push("job", _run_dir(tmp_path / "run"))
    storage.mark_done("job", files, {"name": "job"})
    dest = tmp_path / "dest"
    storage.pull_done("job", dest)
    before = _contents(dest)
    sha = files["checkpoints/latest.pt"]["sha256"]
    (tmp_path / "store" / "runs" / "job" / "blobs" / sha).write_bytes(b"torn")
    (dest / PULLED).unlink()  # make it pull again
    with pytest.raises(RunError, match="missing or damaged"):
        storage.pull_done("job", dest)
    assert _contents(dest) == before
    assert not [p for p in dest.parent.iterdir() if p.name.startswith(".dest.pull-")]


def test_a_job_whose_input_is_half_pushed_does_not_start(tmp_path, monkeypatch):
    storage = Storage(tmp_path / "store")
    storage.push("pretrain/seed0/expert", _run_dir(tmp_path / "expert"))  # a snapshot, never marked done
    monkeypatch.setenv("MEMO_SCRATCH", str(tmp_path / "scratch"))
    job = Job(
        "pretrain/seed0/memo",
        ("imitate", "--expert", "/root/pretrain/seed0/expert", "--out", "/root/pretrain/seed0/memo"),
        ("pretrain/seed0/expert",),
    )
    result = run_stored_job(job, "/root", storage.uri, ("exp", "smoke"))
    assert not result.ok and "not done" in result.error
    assert not list((tmp_path / "scratch").rglob("*.log"))  # its command never ran
    assert storage.done(job.name) is None


def test_a_failed_attempt_is_recorded_in_storage_until_the_next_attempt(tmp_path, monkeypatch):
    storage = Storage(tmp_path / "store")
    monkeypatch.setenv("MEMO_SCRATCH", str(tmp_path / "scratch"))
    job = Job(
        "pretrain/seed0/memo",
        ("imitate", "--expert", "/root/pretrain/seed0/expert", "--out", "/root/pretrain/seed0/memo"),
        ("pretrain/seed0/expert",),
    )
    result = run_stored_job(job, "/root", storage.uri, ("exp", "smoke"))  # its input was never pushed
    assert not result.ok and storage.failure(job.name)["error"] == result.error
    files = storage.push("pretrain/seed0/expert", _run_dir(tmp_path / "expert"))
    storage.mark_done("pretrain/seed0/expert", files, {"ok": True})
    seen = []

    def succeed(job, args, log, resumed, threads, driver, pusher=None):
        seen.append(storage.failure(job.name))  # cleared as the attempt starts
        return runner.JobResult(job.name, True, resumed, 1.0, 1.0, str(log), "", "abc", tuple(job.args))

    monkeypatch.setattr(runner, "_run_command", succeed)
    (tmp_path / "scratch").mkdir(exist_ok=True)
    assert run_stored_job(job, "/root", storage.uri, ("exp", "smoke")).ok
    assert seen == [None] and storage.failure(job.name) is None


def test_a_snapshot_records_its_checkpoints_step(tmp_path):
    storage = Storage(tmp_path / "store")
    run = _run_dir(tmp_path / "run", n=1)
    storage.push("job", run)
    assert storage.checkpoint("job")["progress"] == {}  # latest.pt not a memo checkpoint
    torch.save({"global_step": 4096, "weights": torch.zeros(3)}, run / "checkpoints" / "latest.pt")
    storage.push("job", run)
    assert storage.checkpoint("job")["progress"] == {"global_step": 4096}


def test_the_pusher_beats_while_the_job_runs_and_stops_when_it_ends(tmp_path):
    storage = Storage(tmp_path / "store")
    run = _run_dir(tmp_path / "run", n=1)
    with CheckpointPusher(storage, "job", run, every_s=0.05):
        beat = storage.running("job")
        assert beat is not None and beat["pid"] == os.getpid() and beat["every_s"] == 0.05
        time.sleep(0.2)
        assert storage.running("job")["time"] > beat["time"]  # renewed each interval
    assert storage.running("job") is None  # gone once the job's process ended
    storage.beat("job", every_s=30.0)
    assert storage.running("job", now=time.time() + 3 * 30 + 61) is None  # a dead node's goes stale


def test_the_pusher_pushes_each_new_checkpoint_and_drops_old_blobs(tmp_path):
    storage = Storage(tmp_path / "store")
    run = _run_dir(tmp_path / "run", n=1, tag="a")
    with CheckpointPusher(storage, "job", run, every_s=0.05) as pusher:
        deadline = time.time() + 10
        while pusher.pushes < 1:
            assert time.time() < deadline
            time.sleep(0.02)
        for tag in ("b", "c"):
            (run / "checkpoints" / "latest.pt").write_bytes(tag.encode() * 1000)
            want = pusher.pushes + 1
            while pusher.pushes < want:
                assert time.time() < deadline
                time.sleep(0.02)
    snap = storage.checkpoint("job")["files"]
    storage.pull("job", snap, tmp_path / "pulled")
    assert (tmp_path / "pulled" / "checkpoints" / "latest.pt").read_bytes() == b"c" * 1000
    blobs = {p.name for p in (tmp_path / "store" / "runs" / "job" / "blobs").iterdir()}
    assert blobs == {f["sha256"] for f in snap.values()}  # the earlier snapshots' own blobs are gone


def test_relocate_moves_run_directories_into_scratch_only():
    args = ("transfer", "--from", "/r/pretrain/memo", "--to", "/robots/c.yaml", "--out", "/r/transfer/x")
    assert _relocate(args, "/r", Path("/s")) == (
        "transfer",
        "--from",
        "/s/pretrain/memo",
        "--to",
        "/robots/c.yaml",
        "--out",
        "/s/transfer/x",
    )
    assert _relocate(("--out", "/rx/a"), "/r", Path("/s")) == ("--out", "/rx/a")


def test_s3_storage_round_trip(tmp_path, monkeypatch):
    pytest.importorskip("s3fs", reason="needs s3fs ('.[ray]')")
    boto3 = pytest.importorskip("boto3", reason="needs boto3 ('.[dev]')")
    moto_server = pytest.importorskip("moto.server", reason="needs moto[server] ('.[dev]')")
    server = moto_server.ThreadedMotoServer(ip_address="127.0.0.1", port=0)
    server.start()
    try:
        host, port = server.get_host_and_port()
        for k, v in {
            "AWS_ENDPOINT_URL": f"http://{host}:{port}",
            "AWS_ACCESS_KEY_ID": "testing",
            "AWS_SECRET_ACCESS_KEY": "testing",
            "AWS_DEFAULT_REGION": "us-east-1",
        }.items():
            monkeypatch.setenv(k, v)
        boto3.client("s3").create_bucket(Bucket="memo-storage-test")
        storage = Storage("s3://memo-storage-test/exp")
        run = _run_dir(tmp_path / "run")
        files = storage.push("a/b", run)
        assert storage.done("a/b") is None
        storage.mark_done("a/b", files, {"name": "a/b"})
        storage.pull_done("a/b", tmp_path / "pulled")
        assert _contents(tmp_path / "pulled") == _contents(run)
    finally:
        server.stop()
