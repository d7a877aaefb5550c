"""Run an experiment's jobs on Ray, resuming where a previous invocation stopped.

A job is done when its run directory holds DONE_MARKER (written atomically after its `memo`
command exited 0): done jobs are reused; a job whose run directory exists without the marker
was interrupted and continues with `--resume`; the rest start fresh. Each job runs in its own
process with one CPU (`num_cpus=1`, one torch thread, one physics thread), so N cores run N jobs
and are neither idle nor oversubscribed.

With a storage location (`--storage`, memo.experiments.storage) the jobs share no disk: each
works in its node's scratch folder ($MEMO_SCRATCH), pulls the finished runs it needs, pushes its
run directory whenever its checkpoint changes and at the end, and is done only once its done
marker is in storage, written after the final push. A job whose node died is rerun by Ray on
another node (max_retries) and resumes from its last pushed checkpoint.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import resource
import shutil
import socket
import subprocess
import sys
import time
from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path

from memo.errors import RunError
from memo.experiments.plan import Job, job_dir, plan, select_methods
from memo.experiments.spec import ExperimentSpec, check_robots
from memo.experiments.storage import (
    PULLED,
    CheckpointPusher,
    Storage,
    failure_name,
    file_lock,
    log_key,
    log_name,
    scratch_root,
    storage_apart,
)
from memo.runs import RunDir, atomic_write_text, check_resumable, read_checkpoint

DONE_MARKER = "experiment-job.json"
SUMMARY = "experiment-summary.json"
NODE_RETRIES = 3  # with storage: reruns of a job whose node (or worker process) died
ORDERS = ("spec", "method")  # run_experiments: the order jobs start in across several specs


def job_status(root: Path, job: Job) -> str:
    """'done', 'interrupted' (a checkpoint but no marker), 'stillborn' (killed before its first
    checkpoint: only the config it wrote at start, nothing to resume; or its checkpoint was
    written by an earlier memo, which --resume refuses) or 'new'."""
    run = RunDir(job_dir(root, job))
    if (run.path / DONE_MARKER).is_file():
        return "done"
    if run.has_checkpoint():
        try:
            check_resumable(read_checkpoint(run.latest), run.latest)
        except RunError:
            return "stillborn"
        return "interrupted"
    return "stillborn" if run.path.exists() else "new"


def job_lock(root: Path, job: Job) -> Path:
    """The lock a local job holds while it runs (run_job), in the home of its run."""
    return _lock(Path(job.home or root), job.name)


def job_running(root: Path, job: Job) -> bool:
    """Whether a process holds the job's lock now: it is being run (by this experiment or one
    that shares it). Only tries the lock, never creates it."""
    try:
        fd = os.open(job_lock(root, job), os.O_RDONLY)
    except FileNotFoundError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return False
    finally:
        os.close(fd)


def _comparable(args) -> list[str]:
    """A command with each path reduced to its last part: the same job planned from another
    checkout or runs folder compares equal, a changed flag or robot does not."""
    return [Path(a).name if os.path.isabs(a) else a for a in args]


def _started_record(root: Path, job: Job) -> Path:
    """Where the command a job was first started with is kept (a resume keeps its own settings,
    whatever the plan asks now)."""
    return Path(job.home or root) / ".commands" / f"{job.name.replace('/', '__')}.json"


def _recorded_args(root: Path, job: Job, status: str) -> list[str] | None:
    """The command a done job ran (its marker) or an interrupted one started with; None where
    nothing was recorded (runs from before 2026-12-15)."""
    if status == "done":
        return json.loads((job_dir(root, job) / DONE_MARKER).read_text()).get("args")
    record = _started_record(root, job)
    return json.loads(record.read_text())["args"] if status == "interrupted" and record.is_file() else None


def changed_args(root: Path, job: Job, status: str = "done") -> str | None:
    """How a done (or interrupted) job's recorded command differs from what the plan asks now
    (None: the same, or nothing recorded)."""
    recorded = _recorded_args(root, job, status)
    if not recorded or _comparable(recorded) == _comparable(job.args):
        return None
    was, now = _comparable(recorded), _comparable(job.args)
    added, dropped = (
        list((Counter(now) - Counter(was)).elements()),
        list((Counter(was) - Counter(now)).elements()),
    )
    parts = ([f"the plan now adds `{' '.join(added)}`"] if added else []) + (
        [f"drops `{' '.join(dropped)}`"] if dropped else []
    )
    return ", ".join(parts) or "the same flags in another order"


def check_unchanged(root: Path, jobs: list[Job]) -> None:
    """Refuse to reuse done runs, or resume interrupted ones, made with other arguments than the
    plan's (an edited spec, a changed default): their results would be read as the new settings'."""
    changed = []
    for job in jobs:
        status = job_status(root, job)
        if status in ("done", "interrupted") and (diff := changed_args(root, job, status)):
            changed.append((job, status, diff))
    if changed:
        lines = "\n".join(f"  {job_dir(root, j)} ({status}): {d}" for j, status, d in changed[:8])
        more = f"\n  ... and {len(changed) - 8} more" if len(changed) > 8 else ""
        raise RunError(
            f"{len(changed)} runs were made with other arguments than the spec now plans:\n"
            f"{lines}{more}\nrun into a new --runs folder, or remove those runs to make them again"
        )


@dataclass(frozen=True)
class JobResult:
    name: str
    ok: bool
    resumed: bool
    wall_s: float
    cpu_s: float
    log: str
    error: str = ""
    commit: str | None = None  # the code's git commit ("-dirty": uncommitted changes); None: unknown
    args: tuple[str, ...] = ()  # the job's planned command (a marker written before 2026-12-15: ())


# Data, not code: the matrix's committed runs change while experiments write them, and that
# says nothing about the code that made them (docs/EXPERIMENTS.md).
RUNS_IN_REPO = "experiments/runs"


def code_commit(path: Path | None = None) -> str | None:
    """`git rev-parse HEAD` of the repository holding `path` (default: the memo package), with
    "-dirty" when `git status --porcelain` lists changes outside `RUNS_IN_REPO`; None outside a
    git checkout."""
    where = str(path or Path(__file__).resolve().parents[1])

    def git(*args: str) -> str:
        return subprocess.run(
            ["git", "-C", where, *args], capture_output=True, text=True, check=True, timeout=30
        ).stdout.strip()

    try:
        head = git("rev-parse", "HEAD")
        dirty = bool(git("status", "--porcelain", "--", ":/", f":(top,exclude){RUNS_IN_REPO}"))
    except (OSError, subprocess.SubprocessError):
        return None
    return head + ("-dirty" if dirty else "") if head else None


def _die_with_parent() -> None:
    """Child-process hook: on Linux, get SIGKILL when the Ray worker that started us dies, so an
    interrupted experiment leaves no orphan still writing into a run directory."""
    try:
        import ctypes
        import signal

        ctypes.CDLL("libc.so.6").prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except OSError:
        pass


def _alive(driver: tuple[str, int] | None) -> bool:
    """Whether the `memo experiment run` that submitted this job still runs (when it is on this
    host; on other hosts of a cluster, Ray's own cleanup applies)."""
    if driver is None or driver[0] != socket.gethostname():
        return True
    try:
        os.kill(driver[1], 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _wait_unless_orphaned(proc: subprocess.Popen, driver: tuple[str, int] | None) -> None:
    """Wait for the job; kill it if the experiment was killed meanwhile: a Ray worker can outlive
    its driver for a while, and a rerun would then find two writers in one run directory."""
    while proc.poll() is None:
        if not _alive(driver):
            proc.kill()
            proc.wait()
            return
        time.sleep(0.2)


def _log_name(job: Job) -> str:
    return log_name(job.name)


def failure_record(root: Path, job: Job) -> Path:
    """Beside the job's log: why its last attempt failed (its exit, the log), until it is rerun;
    `memo experiment status` reads it, so a failed job is not shown as not started."""
    return Path(job.home or root) / "logs" / failure_name(job.name)


def _run_command(
    job: Job, args: tuple[str, ...], log: Path, resumed: bool, threads: int, driver, pusher=None
) -> JobResult:
    """Run `memo *args` in a child process, its output appended to `log`; the JobResult."""
    log.parent.mkdir(parents=True, exist_ok=True)
    cmd = [sys.executable, "-m", "memo.cli", *args, "--quiet", *(["--resume"] if resumed else [])]
    env = {**os.environ, "MEMO_THREADS": str(threads), "OMP_NUM_THREADS": str(threads)}
    commit = code_commit()  # the code this job runs, read before it starts
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    with open(log, "a") as f, pusher or contextlib.nullcontext():
        f.write(f"$ {' '.join(cmd)}\n")
        f.flush()
        proc = subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT, env=env, preexec_fn=_die_with_parent)
        _wait_unless_orphaned(proc, driver)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall = time.perf_counter() - start
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return JobResult(
        job.name,
        proc.returncode == 0,
        resumed,
        wall,
        cpu,
        str(log),
        "" if proc.returncode == 0 else f"exit {proc.returncode}; see {log}",
        commit,
        tuple(job.args),
    )


def run_job(job: Job, root: str, threads: int = 1, driver: tuple[str, int] | None = None) -> JobResult:
    """Run one job's `memo` command to completion in a child process (Ray calls this).

    Under the job's lock: a pretraining run shared with another experiment (`job.home`) may be
    wanted by both at once; the second waits for the first, then finds it done and reuses it."""
    if not _alive(driver):
        return JobResult(job.name, False, False, 0.0, 0.0, "", "the experiment that submitted it is gone")
    home = Path(job.home or root)
    with file_lock(job_lock(Path(root), job)):
        status = job_status(Path(root), job)
        if status == "done":  # finished by another experiment meanwhile
            marker = json.loads((job_dir(Path(root), job) / DONE_MARKER).read_text())
            return JobResult(**{**marker, "resumed": False, "wall_s": 0.0, "cpu_s": 0.0})
        if status == "stillborn":  # start over: `memo` refuses to overwrite, and there is nothing to keep
            shutil.rmtree(home / job.name)
        resumed = status == "interrupted"
        record = _started_record(Path(root), job)
        if not resumed or not record.is_file():  # the command this run is made with, from its start
            atomic_write_text(record, json.dumps({"args": list(job.args)}))
        log = home / "logs" / _log_name(job)
        failed = failure_record(Path(root), job)
        failed.unlink(missing_ok=True)  # this attempt's outcome replaces the last one's
        result = _run_command(job, job.args, log, resumed, threads, driver)
        if _alive(driver):  # an orphan's result is not trusted: the rerun redoes it
            if result.ok:
                atomic_write_text(home / job.name / DONE_MARKER, json.dumps(asdict(result), indent=2))
            else:
                atomic_write_text(failed, json.dumps(asdict(result), indent=2))
    return result


def _relocate(args: tuple[str, ...], root: str, scratch: Path) -> tuple[str, ...]:
    """The job's arguments with its run directories (under the experiment root) in `scratch`."""
    root = str(root).rstrip(os.sep)
    return tuple(
        str(scratch) + a[len(root) :] if a == root or a.startswith(root + os.sep) else a for a in args
    )


def _lock(folder: Path, name: str) -> Path:
    """The lock file of job `name` under `folder` (an experiment root or a node's scratch)."""
    return folder / ".locks" / (name.replace("/", "__") + ".lock")


def run_stored_job(
    job: Job,
    root: str,
    storage_uri: str,
    where: tuple[str, str],
    threads: int = 1,
    driver: tuple[str, int] | None = None,
    push_every_s: float = 30.0,
) -> JobResult:
    """Run one job in this node's scratch folder against the storage at `storage_uri` (Ray calls
    this): pull its inputs, pull its last pushed checkpoint (resume) or start fresh, push as it
    goes, push at the end, then write its done marker. `where`: (experiment name, scale)."""
    if not _alive(driver):
        return JobResult(job.name, False, False, 0.0, 0.0, "", "the experiment that submitted it is gone")
    storage = Storage(storage_uri)
    marker = storage.done(job.name)
    if marker is not None:  # finished already (a rerun after its node died once it was done)
        return JobResult(**{**marker["result"], "resumed": False, "wall_s": 0.0, "cpu_s": 0.0})
    storage.clear_failure(job.name)  # this attempt's outcome replaces the last one's
    result = _stored_attempt(job, root, storage, where, threads, driver, push_every_s)
    if not result.ok and _alive(driver):  # `memo experiment status --storage` shows it failed
        storage.mark_failed(job.name, asdict(result))
    return result


def _stored_attempt(job, root, storage, where, threads, driver, push_every_s) -> JobResult:
    """run_stored_job's attempt at a job not done: pull, run with pushes, push, mark done."""
    scratch = scratch_root(storage, *where)
    log = scratch / "logs" / _log_name(job)
    earlier = storage.get_bytes(log_key(job.name))  # the log of its tries on other nodes
    if earlier is not None:
        log.parent.mkdir(parents=True, exist_ok=True)
        log.write_bytes(earlier)
    try:
        for dep in job.after:  # the finished runs it needs, checked against storage's lists
            with file_lock(_lock(scratch, dep)):
                storage.pull_done(dep, scratch / dep)
        here = scratch / job.name
        with file_lock(_lock(scratch, job.name)):
            if here.exists():  # a copy from an earlier try on this node: storage says what holds
                shutil.rmtree(here)
            snapshot = storage.checkpoint(job.name)
            if snapshot is not None:
                storage.pull(job.name, snapshot["files"], here)
                (here / PULLED).unlink(missing_ok=True)
    except RunError as err:
        return JobResult(job.name, False, False, 0.0, 0.0, "", str(err))
    status = job_status(scratch, job)
    if status == "stillborn":  # nothing to resume: start over, here and in storage
        shutil.rmtree(here)
        storage.delete(f"runs/{job.name}/checkpoint.json")
    resumed = status == "interrupted"
    pusher = CheckpointPusher(storage, job.name, here, push_every_s)
    result = _run_command(job, _relocate(job.args, root, scratch), log, resumed, threads, driver, pusher)
    result = JobResult(**{**asdict(result), "log": f"{storage.uri}/{log_key(job.name)}"})
    with contextlib.suppress(OSError):
        storage.put_file(log_key(job.name), log)
    if result.ok and _alive(driver):  # an orphan's result is not trusted: the rerun redoes it
        files = storage.push(job.name, here, pusher.uploaded)  # every blob, then the list...
        storage.mark_done(job.name, files, asdict(result))  # ...then, last, the done marker
        storage.prune(job.name, files)
        atomic_write_text(here / DONE_MARKER, json.dumps(asdict(result), indent=2))
    return result


def stored_status(storage: Storage, job: Job) -> str:
    """'done', 'interrupted' (a pushed checkpoint, no done marker) or 'new', as storage says."""
    if storage.done(job.name) is not None:
        return "done"
    snapshot = storage.checkpoint(job.name)
    return "interrupted" if snapshot and "checkpoints/latest.pt" in snapshot["files"] else "new"


def pull_experiment(
    spec: ExperimentSpec, scale: str, root: Path, storage: Storage, transfers_only: bool = True
) -> int:
    """Copy the finished runs (by default the transfers: what the report reads) and the summary
    from storage into `root`; copies pulled before of runs that are no longer done are removed.
    Returns how many runs were done."""
    done = 0
    for job in plan(spec, scale, root):
        if transfers_only and not (job.robot and job.seed is not None):
            continue
        here = root / job.name
        if storage.done(job.name) is not None:
            storage.pull_done(job.name, here)
            done += 1
        elif (here / PULLED).is_file():
            shutil.rmtree(here)
    summary = storage.get_bytes(SUMMARY)
    if summary is not None:
        atomic_write_text(root / SUMMARY, summary.decode())
    return done


def _init_ray(address: str | None, num_cpus: int | None):
    try:
        import ray
    except ImportError:
        raise RunError("Ray is not installed: pip install -e '.[ray]'") from None
    if address:
        ray.init(address=address, log_to_driver=False)
    else:
        ray.init(
            address="local",  # a new Ray, even where `ray start` runs a cluster on this machine
            num_cpus=num_cpus or os.cpu_count(),
            include_dashboard=False,
            log_to_driver=False,
            runtime_env={"env_vars": {"PYTHONPATH": os.pathsep.join(sys.path)}},
        )
    return ray


def run_experiment(
    spec: ExperimentSpec,
    scale: str,
    root: Path,
    address: str | None = None,
    num_cpus: int | None = None,
    progress=None,
    storage: str | None = None,
    push_every_s: float = 30.0,
    methods: list[str] | None = None,
) -> dict:
    """Run (or resume) every job of `spec` at `scale` under `root`; returns the summary.
    `storage`: where the runs live (a directory or an fsspec URL; default: `root` itself, every
    job working in it directly, which needs one machine or a filesystem every node shares).
    `methods`: only those methods' jobs and what they need (plan.select_methods)."""
    check_methods([spec], methods)
    jobs = select_methods(plan(spec, scale, root), methods)  # a bad spec fails before a folder is made
    check_robots([spec])  # so does a robot that does not build
    store = storage_apart(storage, root)
    if store is not None and spec.pretraining_from is not None:
        raise RunError(
            f"{spec.source}: pretraining_from reads another experiment's runs from the disk beside this "
            "one's; with --storage, run the jobs without it (or give both experiments one spec)"
        )
    root.mkdir(parents=True, exist_ok=True)
    with _exclusive(root):
        return _run_locked(spec, scale, root, jobs, address, num_cpus, progress, store, push_every_s)


@contextlib.contextmanager
def _exclusive(root: Path):
    """One `memo experiment run` per root at a time: two would resume the same runs at once."""
    lock = open(root / ".lock", "w")
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        lock.close()
        raise RunError(f"{root} is in use by another `memo experiment run`; wait for it or stop it") from None
    try:
        yield
    finally:
        fcntl.flock(lock, fcntl.LOCK_UN)
        lock.close()


def _run_locked(spec, scale, root, jobs, address, num_cpus, progress, store=None, push_every_s=30.0) -> dict:
    if store is None:
        check_unchanged(root, jobs)
        pending = [j for j in jobs if job_status(root, j) != "done"]
    else:
        pending = [j for j in jobs if stored_status(store, j) != "done"]
    pending = by_method_priority(pending, spec.methods)
    ray = _init_ray(address, num_cpus)
    # Without storage a job is never retried by Ray (its rerun is the next `memo experiment run`);
    # with it, a job whose node died is rerun on another and resumes from its last push.
    remote = ray.remote(num_cpus=1, max_retries=0 if store is None else NODE_RETRIES)(_run_after)
    driver = (socket.gethostname(), os.getpid())
    stored = None if store is None else (store.uri, (spec.name, scale), push_every_s)
    names = {j.name for j in pending}
    queue = [
        Queued(j.name, j, tuple(d for d in j.after if d in names), (j, str(root), driver, stored))
        for j in pending
    ]
    start = time.perf_counter()
    try:
        results = list(_schedule(ray, remote, queue, progress, overbook=bool(address)).values())
        cpus = _cluster_cpus(ray, num_cpus, address)
    finally:
        ray.shutdown()
    wall = time.perf_counter() - start
    summary = _summarise(spec, scale, jobs, results, wall, cpus)
    if results:  # a rerun that reused everything keeps the summary of the run that did the work
        atomic_write_text(root / SUMMARY, json.dumps(summary, indent=2))
        if store is not None:
            store.put_json(SUMMARY, summary)
    failed = [r for r in results if not r.ok]
    if failed:
        raise RunError("jobs failed:\n" + "\n".join(f"  {r.name}: {r.error}" for r in failed))
    return summary


@dataclass(frozen=True)
class Stage:
    """Specs whose jobs start together, in `order` (ORDERS), only `methods`' jobs and what they
    need (None: every job); `title` names the stage in progress lines (memo.experiments.matrix)."""

    specs: tuple[ExperimentSpec, ...]
    order: str = "spec"
    methods: tuple[str, ...] | None = None
    title: str = ""


def run_experiments(
    specs: list[ExperimentSpec],
    scale: str,
    runs: Path,
    address: str | None = None,
    num_cpus: int | None = None,
    progress=None,
    order: str = "spec",
    methods: list[str] | None = None,
) -> list[dict]:
    """Run (or resume) several experiments in one Ray session, each in RUNS/<name>/<scale>; one
    summary per spec. The cores stay busy across them: a spec's last jobs (its slowest seed's
    transfers) run beside the next spec's first, where one `memo experiment run` per spec would
    leave cores idle at each spec's end. A free core takes the first job whose dependencies
    finished, in `order`: "spec", spec by spec, then method by method (an earlier spec's
    transfers go before a later spec's pretraining); "method", method by method across the
    specs (every spec's experts, then every spec's jobs of the first method, ...; methods ranked
    by their first appearance in the specs' lists), so that each spec's main comparison is
    complete before any spec's later methods start. A job two specs plan (a shared pretraining)
    runs once. `methods`: only those methods' jobs and what they need (plan.select_methods)."""
    stage = Stage(tuple(specs), order, tuple(methods) if methods else None)
    return run_stages([stage], scale, runs, address, num_cpus, progress)


def run_stages(
    stages: list[Stage],
    scale: str,
    runs: Path,
    address: str | None = None,
    num_cpus: int | None = None,
    progress=None,
) -> list[dict]:
    """Run (or resume) the stages' jobs in one Ray session, each spec's in RUNS/<name>/<scale>;
    one summary per spec (the first stage that names a spec gives its place). A free core takes
    the first job whose dependencies finished, every stage's jobs ranked before the next
    stage's (`queue_stages`), so a stage's last jobs run beside the next stage's first instead
    of leaving a core idle until the stage ends."""
    for stage in stages:
        if stage.order not in ORDERS:
            raise RunError(f"--order {stage.order!r}: one of {', '.join(ORDERS)}")
        check_methods(list(stage.specs), stage.methods)
    check_robots(list({spec.source: spec for stage in stages for spec in stage.specs}.values()))
    planned = plan_stages(stages, scale, runs)
    specs = {root: spec for stage in planned for spec, root, _ in stage}  # the planned roots: the keys below
    with contextlib.ExitStack() as stack:
        for root in specs:
            root.mkdir(parents=True, exist_ok=True)
            stack.enter_context(_exclusive(root))
        ray = _init_ray(address, num_cpus)
        remote = ray.remote(num_cpus=1, max_retries=0)(_run_after)
        driver = (socket.gethostname(), os.getpid())
        start = time.perf_counter()
        try:
            for _, root, jobs in (entry for stage in planned for entry in stage):
                check_unchanged(root, jobs)
            ranked = [item for stage in queue_stages(stages, planned, driver) for item in stage]
            by_key = _schedule(ray, remote, ranked, progress, overbook=bool(address))
            cpus = _cluster_cpus(ray, num_cpus, address)
        finally:
            ray.shutdown()
    wall = time.perf_counter() - start
    summaries = []
    for root, spec in specs.items():
        jobs = list({j.name: j for stage in planned for _, r, js in stage if r == root for j in js}.values())
        mine = [by_key[job_dir(root, j)] for j in jobs if job_dir(root, j) in by_key]
        summary = _summarise(spec, scale, jobs, mine, wall, cpus)
        if mine:
            atomic_write_text(root / SUMMARY, json.dumps(summary, indent=2))
        summaries.append(summary)
    failed = [r for r in by_key.values() if not r.ok]
    if failed:
        raise RunError("jobs failed:\n" + "\n".join(f"  {r.name}: {r.error}" for r in failed))
    return summaries


Planned = list[tuple[ExperimentSpec, Path, list[Job]]]  # one stage's specs, their roots, the jobs selected


def plan_stages(stages: list[Stage], scale: str, runs: Path) -> list[Planned]:
    """Per stage, each spec with its root (RUNS/<name>/<scale>) and the jobs the stage selects."""
    out = []
    runs = Path(runs).absolute()  # a shared pretraining's home is absolute: one key per job folder
    for stage in stages:
        roots = [runs / s.name / scale for s in stage.specs]
        out.append(
            [
                (s, r, select_methods(plan(s, scale, r), stage.methods))
                for s, r in zip(stage.specs, roots, strict=True)
            ]
        )
    return out


def queue_stages(stages: list[Stage], planned: list[Planned], driver=None) -> list[list[Queued]]:
    """Per stage, its jobs not yet done, in the order a free core takes them (the stages' lists
    one after the other): each stage in its order (see run_experiments), every job once (a job
    an earlier stage or spec queued, a shared pretraining, keeps that place); each with the keys
    of the queued jobs it needs."""
    queue: dict[Path, Queued] = {}  # job directory -> the job, across stages and specs
    ranked: list[list[Queued]] = []
    for stage, specs in zip(stages, planned, strict=True):
        mine = []
        for spec, root, jobs in specs:
            by_name = {j.name: j for j in jobs}
            for job in by_method_priority([j for j in jobs if job_status(root, j) != "done"], spec.methods):
                key = job_dir(root, job)
                if key in queue:
                    continue
                needs = tuple(d for d in (job_dir(root, by_name[n]) for n in job.after) if d in queue)
                queue[key] = Queued(key, job, needs, (job, str(root), driver, None))
                mine.append(queue[key])
        if stage.order == "method":
            mine = by_method_across_specs(mine, [spec.methods for spec in stage.specs])
        ranked.append(mine)
    return ranked


def check_methods(specs: list[ExperimentSpec], methods: list[str] | None) -> None:
    """`--methods` names methods of the specs: a typo would otherwise select nothing, silently."""
    known = {m for spec in specs for m in spec.methods}
    unknown = [m for m in methods or () if m not in known]
    if unknown:
        names = ", ".join(spec.source or spec.name for spec in specs)
        raise RunError(
            f"--methods {' '.join(unknown)}: not a method of {names}; their methods: {', '.join(sorted(known))}"
        )


@dataclass(frozen=True)
class Queued:
    """A job waiting to run: its key, the keys of the queued jobs it needs, _run_after's args."""

    key: object
    job: Job
    needs: tuple
    args: tuple


def _schedule(ray, remote, queue: list[Queued], progress, overbook: bool = False) -> dict:
    """Run the queued jobs on Ray; each one's JobResult under its key, in the order they finish.

    The driver keeps the order: whenever a core is free it submits the first job in `queue`
    whose needs have all finished, and at most as many jobs as the cluster has CPUs are
    submitted at once. (Ray's own queue is first come, first served by the time a task's
    arguments are ready: with every job submitted at once, a dependant, ready only once its
    pretraining finished, ran after every job of every later experiment that needed nothing.)
    With `overbook` (a cluster given by address, which may autoscale) up to twice as many: the
    autoscaler adds nodes only for tasks that wait for a CPU, and a job that becomes ready then
    waits behind at most one cluster's worth of others. A job whose needs failed is skipped
    without being submitted."""
    waiting, running, out = list(queue), {}, {}
    while waiting or running:
        cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))  # nodes may join or leave
        capacity = 2 * cpus if overbook else cpus
        for item in list(waiting):
            if len(running) >= capacity:
                break
            if not all(k in out for k in item.needs):
                continue
            waiting.remove(item)
            broken = [out[k].name for k in item.needs if not out[k].ok]
            if broken:
                _finish(
                    out,
                    item.key,
                    JobResult(item.job.name, False, False, 0.0, 0.0, "", f"skipped: {broken} failed"),
                    len(queue),
                    progress,
                )
                continue
            running[remote.remote(*item.args, *(out[k] for k in item.needs))] = item.key
        if not running:
            if waiting:  # cannot happen for a queue in dependency order; a guard against a hang
                raise RunError(f"jobs wait for jobs not queued: {[w.job.name for w in waiting]}")
            break
        done, _ = ray.wait(list(running), num_returns=1)
        _finish(out, running.pop(done[0]), ray.get(done[0]), len(queue), progress)
    return out


def _finish(out: dict, key, result: JobResult, total: int, progress) -> None:
    """Record a finished job; progress(result, done, total, key) where one is given (the key:
    the job's name for one spec, its run directory for several, whose names can repeat)."""
    out[key] = result
    if progress is not None:
        progress(result, len(out), total, key)


def _cluster_cpus(ray, num_cpus: int | None, address: str | None) -> int:
    return num_cpus or (int(ray.cluster_resources().get("CPU", 0)) if address else os.cpu_count()) or 1


def by_method_across_specs(queue: list[Queued], method_lists: list) -> list[Queued]:
    """`queue` (spec by spec) reordered method by method: experts first, then the methods in
    the order they first appear in `method_lists`; the spec order kept within a method (a
    stable sort, so a dependency, an expert or its own method's pretraining, stays first)."""
    rank: dict[str, int] = {}
    for methods in method_lists:
        for m in methods:
            rank.setdefault(m, len(rank))
    return sorted(queue, key=lambda q: -1 if not q.job.method else rank.get(q.job.method, len(rank)))


def by_method_priority(jobs: list[Job], methods) -> list[Job]:
    """`jobs` in the order of the spec's methods (experts first), plan order within a method.
    The driver starts jobs in this order as cores free up, so the first methods' seeds finish
    first: a comparison of the main methods is complete before the ablations listed after them
    have started. Dependencies stay before dependants: a job depends on the expert or on the
    pretraining of its own method, which comes earlier in plan order (`_schedule` submits each
    job once they finished)."""
    rank = {m: i for i, m in enumerate(methods)}
    return sorted(jobs, key=lambda j: -1 if not j.method else rank.get(j.method, len(rank)))


def _run_after(job: Job, root: str, driver: tuple[str, int], stored, *deps: JobResult) -> JobResult:
    """Run `job` (submitted once the jobs it needs have finished, their results as `deps`).
    `stored`: None (runs in `root`) or (storage URI, (experiment, scale), push interval)."""
    broken = [d.name for d in deps if not d.ok]
    if broken:
        return JobResult(job.name, False, False, 0.0, 0.0, "", f"skipped: {broken} failed")
    if stored is None:
        return run_job(job, root, driver=driver)
    uri, where, every = stored
    return run_stored_job(job, root, uri, where, driver=driver, push_every_s=every)


def _summarise(
    spec: ExperimentSpec, scale: str, jobs: list[Job], results: list[JobResult], wall: float, cpus: int
) -> dict:
    cpu = sum(r.cpu_s for r in results)
    return {
        "experiment": spec.name,
        "scale": scale,
        "jobs": len(jobs),
        "ran": len(results),
        "reused": len(jobs) - len(results),
        "resumed": sum(r.resumed for r in results),
        "wall_s": round(wall, 1),
        "job_cpu_s": round(cpu, 1),
        "cpus": cpus,
        "core_busy_share": round(cpu / (wall * cpus), 3) if wall > 0 else None,
    }
