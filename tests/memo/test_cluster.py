"""`memo experiment run --address --storage s3://...` on a Ray cluster whose nodes share no disk.

A head and two worker nodes on this machine (ray.cluster_utils.Cluster), each worker with its
own scratch folder ($MEMO_SCRATCH), and moto's S3 server on localhost as the storage. The
experiment runs through the cluster; the worker running the expert is killed once the expert
has pushed a checkpoint; Ray reruns the expert on the other node, which resumes it from
storage. The report must equal the one of a plain one-machine run of the same spec and seeds.
"""

import contextlib
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

pytest.importorskip("ray", reason="the cluster test needs Ray: pip install -e '.[ray]'")
pytest.importorskip("s3fs", reason="the cluster test needs s3fs: pip install -e '.[ray]'")
pytest.importorskip("boto3", reason="the cluster test needs boto3: pip install -e '.[dev,ray]'")
moto_server = pytest.importorskip("moto.server", reason="the cluster test needs moto[server]: '.[dev]'")

ROOT = Path(__file__).resolve().parents[2]
BUCKET = "memo-cluster-test"
# One seed, one transfer robot: the expert (killed and resumed on the other node), the
# imitation that pulls it, and two transfers. The expert runs 16 updates so that it is caught
# between its first pushed checkpoint and its end.
SPEC = """\
name: cluster
train_robot: {robots}/centipede-4.yaml
transfer_robots: [{robots}/centipede-6.yaml]
task: locomotion-frozen
methods: [memo, rl-mlp]
seeds: [0]
scales:
  smoke: {{expert_steps: 4096, imitation_iterations: 2, transfer_steps: 1536, num_envs: 4, rollout_steps: 64,
          minibatches: 2, imitation_steps: 32, validation_episodes: 2}}
"""
EXPERT = "pretrain/seed0/expert"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def s3():
    """moto's S3 server on a free localhost port, with one bucket; the env a client needs."""
    import logging

    import boto3

    logging.getLogger("werkzeug").setLevel(logging.WARNING)  # a line per request otherwise
    server = moto_server.ThreadedMotoServer(ip_address="127.0.0.1", port=_free_port())
    server.start()
    host, port = server.get_host_and_port()
    env = {
        "AWS_ENDPOINT_URL": f"http://{host}:{port}",
        "AWS_ACCESS_KEY_ID": "testing",
        "AWS_SECRET_ACCESS_KEY": "testing",
        "AWS_DEFAULT_REGION": "us-east-1",
    }
    with pytest.MonkeyPatch.context() as m:
        for k, v in env.items():
            m.setenv(k, v)
        client = boto3.client("s3")
        client.create_bucket(Bucket=BUCKET)
        yield env, client
    server.stop()


@pytest.fixture(scope="module")
def ray_dir():
    """Ray's temp folder for this module (short: socket paths must fit in 107 bytes)."""
    folder = Path(tempfile.mkdtemp(prefix="memo-rc-", dir="/tmp"))
    with pytest.MonkeyPatch.context() as m:
        m.setenv("RAY_TMPDIR", str(folder))
        yield folder
    try:  # the cluster, the lost node and the local run's Ray: nothing of theirs still runs
        deadline = time.time() + 30
        while str(folder) in subprocess.run(["ps", "-eo", "args"], capture_output=True, text=True).stdout:
            assert time.time() < deadline, f"Ray processes still running for {folder}"
            time.sleep(0.5)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _env(extra: dict) -> dict:
    """The environment of a Ray node or a `memo` command; RAY_ADDRESS (which the Cluster sets
    in this process) only where given: without it, `memo experiment run` starts its own Ray."""
    return {
        **{k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"},
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep),
        "RAY_AUTH_MODE": "disabled",
        "RAY_USAGE_STATS_ENABLED": "0",
        **extra,
    }


def _memo(*args, cwd, env) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "memo.cli", *map(str, args)],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def _finish(proc: subprocess.Popen, timeout: float = 400) -> str:
    out, _ = proc.communicate(timeout=timeout)
    assert proc.returncode == 0, out
    return out


def _report_args(spec: Path, root: Path) -> tuple:
    return ("experiment", "report", spec, "--scale", "smoke", "--root", root)


def _results(root: Path) -> str:
    """REPORT.md without what differs between two runs of the same experiment."""
    text = (root / "report" / "REPORT.md").read_text()
    # Wall time, the command and the commits the jobs ran at (others may commit meanwhile)
    # differ from run to run; the results must not.
    skip = ("Wall time", "Made by")
    lines = text.splitlines()
    return "\n".join(x for x in lines if not x.startswith(skip) and not re.search(r"[0-9a-f]{40}", x))


def _descendants(pid: int) -> list[int]:
    """Every process below `pid` (from /proc)."""
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    out, todo = [], [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            out.append(child)
            todo.append(child)
    return out


def _lose_node(cluster, node) -> None:
    """The node dies at once, its raylet, its workers and the jobs they run, like a machine lost."""
    raylet = node.all_processes["raylet"][0].process.pid
    for pid in [raylet, *_descendants(raylet)]:
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)
    cluster.remove_node(node, allow_graceful=False)


def _exists(client, key: str) -> bool:
    return client.list_objects_v2(Bucket=BUCKET, Prefix=key).get("KeyCount", 0) > 0


@pytest.mark.slow
# three Ray nodes and three jobs: 270 s alone on this 2-core machine, over the suite's 600 s
# beside the suite's other worker and two experiment jobs (2026-12-23)
@pytest.mark.timeout(1200)
def test_cluster_run_survives_a_lost_node_and_reports_as_one_machine(tmp_path, s3, ray_dir):
    from ray.cluster_utils import Cluster

    env_s3, client = s3
    spec = tmp_path / "cluster.yaml"
    spec.write_text(SPEC.format(robots=ROOT / "robots"))
    scratch = {n: tmp_path / f"scratch-{n}" for n in ("a", "b")}
    fast_failure = {  # a dead node is noticed in a few seconds, not the default ~30 s
        "health_check_initial_delay_ms": 1000,
        "health_check_period_ms": 500,
        "health_check_timeout_ms": 500,
        "health_check_failure_threshold": 3,
    }
    t0, local = time.perf_counter(), None
    cluster = Cluster(
        initialize_head=True,
        head_node_args={"num_cpus": 0, "include_dashboard": False, "_system_config": fast_failure},
        enable_token_auth=False,
    )
    try:
        nodes = {  # both start at once
            n: cluster.add_node(
                num_cpus=1, env_vars={**_env(env_s3), "MEMO_SCRATCH": str(scratch[n])}, wait=False
            )
            for n in ("a", "b")
        }
        cluster.wait_for_nodes()
        print(f"cluster up {time.perf_counter() - t0:.1f} s")
        storage = f"s3://{BUCKET}/exp"
        env = _env({**env_s3, "RAY_ADDRESS": cluster.address})
        run = _memo(
            "experiment",
            "run",
            spec,
            "--scale",
            "smoke",
            "--root",
            tmp_path / "driver",
            "--address",
            cluster.address,
            "--storage",
            storage,
            "--push-every",
            "0.2",
            cwd=tmp_path,
            env=env,
        )
        # Kill the node running the expert once a checkpoint of it is in storage, before it ends.
        expert_ckpt, expert_done = (
            f"exp/runs/{EXPERT}/checkpoint.json",
            f"exp/runs/{EXPERT}/experiment-job.json",
        )
        deadline, victim = time.time() + 240, None
        while victim is None:
            assert time.time() < deadline, "the expert pushed no checkpoint in time"
            assert run.poll() is None, run.communicate()[0]
            if _exists(client, expert_ckpt):
                assert not _exists(client, expert_done), "the expert finished before it could be killed"
                victim = next(n for n in scratch if any(scratch[n].glob(f"*/{EXPERT}/checkpoints/latest.pt")))
            else:
                time.sleep(0.05)
        print(f"victim {victim} at {time.perf_counter() - t0:.1f} s")
        _lose_node(cluster, nodes[victim])
        shutil.rmtree(scratch[victim])  # its disk is gone with it
        # Meanwhile, on the core the lost node leaves idle (both, once the cluster is done): the
        # same experiment on one machine.
        local = _memo(
            "experiment", "run", spec, "--scale", "smoke", "--root", tmp_path / "local", "--num-cpus", "2",
            cwd=tmp_path, env=_env({}),
        )  # fmt: skip
        out = _finish(run)
        print(f"cluster run done {time.perf_counter() - t0:.1f} s")
    except BaseException:
        if local is not None:
            local.kill()
        raise
    finally:
        cluster.shutdown()
    # The report of the cluster's runs, read from storage, while the local run ends.
    pulled = tmp_path / "pulled"
    report = _memo(*_report_args(spec, pulled), "--storage", storage, cwd=tmp_path, env=_env(env_s3))
    status_args = ("experiment", "status", spec, "--scale", "smoke", "--root", tmp_path / "driver")
    status = _memo(*status_args, "--storage", storage, cwd=tmp_path, env=_env(env_s3))
    _finish(local)
    print(f"local run done {time.perf_counter() - t0:.1f} s")
    local_report = _memo(*_report_args(spec, tmp_path / "local"), cwd=tmp_path, env=_env({}))
    _finish(report)
    _finish(local_report)
    print(f"reports done {time.perf_counter() - t0:.1f} s")
    ran, reused = map(int, re.search(r"(\d+) jobs run, (\d+) reused", out).groups())
    assert (ran, reused) == (4, 0), out
    # as storage says it: every job done, none left running (each heartbeat removed at its end)
    assert f"(smoke, {storage}): 4 done, 0 running, 0 interrupted, 0 not started" in _finish(status)
    summary = client.get_object(Bucket=BUCKET, Key="exp/experiment-summary.json")["Body"].read().decode()
    assert '"resumed": 1' in summary, summary  # the expert, from the checkpoint the lost node pushed
    assert not scratch[victim].exists()  # nothing the survivor used came from the lost node's disk
    assert _exists(client, f"exp/runs/{EXPERT}/experiment-job.json")
    cluster_report = _results(pulled)
    assert cluster_report == _results(tmp_path / "local")
    assert "| memo |" in cluster_report and "| rl-mlp |" in cluster_report
