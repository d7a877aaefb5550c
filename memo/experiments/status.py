"""`memo experiment status SPEC... [--runs DIR]`: how far each experiment is, without running
anything: per spec and method, how many of its jobs are done, running (a process holds the job's
lock: memo.experiments.runner's job_running), interrupted (a checkpoint to resume from), failed
(its last attempt exited with an error: runner.failure_record) or not started, read from the run
directories (memo.experiments.runner's job_status), and how far each running, interrupted or
failed job got. A job shared with another experiment (pretraining_from) is
listed under each spec that plans it, where it lives. `memo experiment matrix FILE --status`
says the same per stage of a matrix file (matrix_status_lines), with each stage's estimate and
the whole matrix's. `memo experiment status SPEC --storage URI` reads the same facts from a
cluster run's storage instead (StoredRuns: done markers, heartbeats, failure records and the
pushed checkpoints' steps; memo.experiments.storage).

It also estimates the CPU time left: each unfinished job costs what the finished jobs of the same
method and stage (its pretraining, or its transfer to the same target) took, by their done
markers' CPU seconds (a job finished in one go; a resumed one recorded only its last part),
less the share an interrupted job has done; without any, what finished jobs of the same class
took per PPO update or DAgger iteration; without those, given a file of measured updates
(`--measured`, written by benchmarks/matrix_cost.py), a PPO job's updates at its class's
measured cost, calibrated by the finished jobs (CostModel). A job with nothing to go by has no
estimate and is counted as such."""

from __future__ import annotations

import json
import math
import os
import statistics
from dataclasses import dataclass, field
from pathlib import Path

from memo.errors import RunError
from memo.experiments.plan import IMITATION_ABLATION, Job, job_dir, plan
from memo.experiments.runner import DONE_MARKER, failure_record, job_running, job_status
from memo.experiments.spec import FINE_TUNED_EXPERT, PPO_PRETRAINED, ExperimentSpec
from memo.experiments.storage import LATEST, Storage

STATES = ("done", "running", "interrupted", "failed", "new")


@dataclass
class Estimate:
    """The estimated CPU time left of a set of unfinished jobs."""

    cpu_s: float = 0.0
    estimated: int = 0  # jobs with finished jobs to go by (CostModel)
    unknown: int = 0  # jobs without

    def add(self, cpu_s: float | None, share: float) -> None:
        """One job more: `share` of its planned steps left, `cpu_s` its whole cost (or None)."""
        if cpu_s is None:
            self.unknown += 1
        else:
            self.cpu_s += share * cpu_s
            self.estimated += 1

    def __add__(self, other: Estimate) -> Estimate:
        return Estimate(
            self.cpu_s + other.cpu_s, self.estimated + other.estimated, self.unknown + other.unknown
        )

    def text(self) -> str:
        """'~1.2 core-h left for 5 jobs, 3 without an estimate'."""

        def jobs(n: int) -> str:
            return f"{n} job{'s' * (n != 1)}"

        parts = [f"~{self.cpu_s / 3600:.1f} core-h left for {jobs(self.estimated)}"] if self.estimated else []
        if self.unknown:
            parts.append(f"{jobs(self.unknown) if not self.estimated else self.unknown} without an estimate")
        return ", ".join(parts)

    def hours_text(self, cores: int) -> str:
        """' (at least ~7.4 h on 2 cores)' for the estimated jobs ('' without any, or for 0
        cores): a floor, since a job waits for the jobs it needs and a run's last jobs leave
        cores idle."""
        if not self.estimated or cores < 1:
            return ""
        return f" (at least ~{self.cpu_s / 3600 / cores:.1f} h on {cores} core{'s' * (cores != 1)})"


@dataclass
class MethodStatus:
    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(STATES, 0))
    progress: list[str] = field(default_factory=list)  # begun jobs: "<name> at <done> of <total> <unit>"
    left: Estimate = field(default_factory=Estimate)  # of its unfinished jobs


def _progress_key(job: Job) -> tuple[str, str, str]:
    """(the checkpoint's counter, the flag of its planned total, their unit) of a job: env steps
    of a PPO job, DAgger iterations of an imitation."""
    if job.args[0] == "imitate":
        return "iteration", "--iterations", "iterations"
    return "global_step", "--steps", "steps"


class LocalRuns:
    """What the status reads of a job, from its run directory under `root` (what run_job
    leaves: the done marker, the lock a running job holds, the failure record, the checkpoint)."""

    def __init__(self, root: Path):
        self.root = root

    def where(self) -> str:
        return str(self.root)

    def state(self, job: Job) -> str:
        """One of STATES: a job killed before its first checkpoint (stillborn) is "new" (it
        starts over); an unfinished one whose lock a process holds is "running"; one whose last
        attempt exited with an error (runner.failure_record) is "failed" until it is rerun (a
        rerun resumes it from its checkpoint, if it has one)."""
        status = job_status(self.root, job)
        state = "new" if status == "stillborn" else status
        if state == "done":
            return state
        if job_running(self.root, job):
            return "running"
        return "failed" if failure_record(self.root, job).is_file() else state

    def checkpoint_count(self, job: Job) -> int | None:
        """The steps (iterations) its checkpoint has done: 0 before its first."""
        from memo.runs import RunDir, read_checkpoint

        run = RunDir(job_dir(self.root, job))
        return int(read_checkpoint(run.latest).get(_progress_key(job)[0], 0)) if run.has_checkpoint() else 0

    def failure(self, job: Job) -> str:
        """A failed job's error as its record says it ("exit 1; see <log>")."""
        try:
            return str(json.loads(failure_record(self.root, job).read_text()).get("error", "")) or "failed"
        except (OSError, ValueError):
            return "failed"

    def finished_cpu_s(self, job: Job) -> float | None:
        """The CPU seconds of a job finished in one go (its done marker), else None."""
        try:
            marker = json.loads((job_dir(self.root, job) / DONE_MARKER).read_text())
        except (OSError, ValueError):
            return None
        return _one_go_cpu_s(marker)


class StoredRuns:
    """The same facts from a cluster run's storage (run_stored_job's objects): the done marker;
    "running" while a fresh heartbeat says the job's process runs (a dead node's goes stale in
    a few push intervals: Storage.running); the failure record; the pushed checkpoint's step
    (recorded in each snapshot). A job's objects are read once per status."""

    def __init__(self, storage: Storage):
        self.storage = storage
        self._read: dict[tuple[str, str], dict | None] = {}

    def where(self) -> str:
        return self.storage.uri

    def _once(self, what: str, job: Job) -> dict | None:
        """Storage's `what` ("checkpoint", "done", "failure") of a job, read once."""
        key = (what, job.name)
        if key not in self._read:
            self._read[key] = getattr(self.storage, what)(job.name)
        return self._read[key]

    def _snapshot(self, job: Job) -> dict | None:
        return self._once("checkpoint", job)

    def state(self, job: Job) -> str:
        if self._once("done", job) is not None:
            return "done"
        if self.storage.running(job.name) is not None:
            return "running"
        if self._once("failure", job) is not None:
            return "failed"
        snapshot = self._snapshot(job)
        return "interrupted" if snapshot and LATEST in snapshot["files"] else "new"

    def checkpoint_count(self, job: Job) -> int | None:
        """Its last pushed checkpoint's steps (0 before the first push; None for a snapshot
        pushed by a memo that did not record them)."""
        snapshot = self._snapshot(job)
        if not snapshot or LATEST not in snapshot["files"]:
            return 0
        count = snapshot.get("progress", {}).get(_progress_key(job)[0])
        return None if count is None else int(count)

    def failure(self, job: Job) -> str:
        record = self._once("failure", job) or {}
        return str(record.get("error", "")) or "failed"

    def finished_cpu_s(self, job: Job) -> float | None:
        marker = self._once("done", job)
        return None if marker is None else _one_go_cpu_s(marker.get("result", {}))


Runs = LocalRuns | StoredRuns  # where the status reads its facts


def _one_go_cpu_s(marker: dict) -> float | None:
    """A done marker's CPU seconds if the job finished in one go (a resumed one recorded only
    its last part), else None."""
    ok = marker.get("ok") and not marker.get("resumed") and marker.get("cpu_s", 0) > 0
    return float(marker["cpu_s"]) if ok else None


def job_steps(root: Path, job: Job, runs: Runs | None = None) -> tuple[int | None, int | None, str]:
    """(done, planned or None, unit) of a begun job, from its checkpoint (0 before its first;
    None where storage holds a checkpoint without its step)."""
    _key, flag, unit = _progress_key(job)
    total = job.arg(flag)
    done = (runs or LocalRuns(root)).checkpoint_count(job)
    return done, None if total is None else int(total), unit


def share_left(root: Path, job: Job) -> float:
    """The share of a job's planned steps (an imitation's iterations) still to run, by its last
    checkpoint: 1.0 for a job not begun or without a planned total."""
    done, total, _ = job_steps(root, job)
    return _share_left(done, total)


def _share_left(done: int | None, total: int | None) -> float:
    return 1.0 - min(done / total, 1.0) if total and done is not None else 1.0


def _progress(name: str, done: int | None, total: int | None, unit: str) -> str:
    """'<name> at <done> of <total> <unit>' for a begun job."""
    if done is None:
        return f"{name} at a pushed checkpoint (its {unit} not recorded)"
    return f"{name} at {done:,}" + (f" of {total:,} {unit}" if total else f" {unit}")


def _stage(job: Job) -> tuple[str, str]:
    """(method, "pretrain" or "transfer/<target>"): jobs that cost alike."""
    parts = job.name.split("/")
    return job.method or "expert", parts[0] if parts[0] == "pretrain" else "/".join(parts[:2])


def _cost_key(root: Path, job: Job) -> tuple[Path, str, str]:
    """Jobs that cost alike across a matrix: the same stage of one experiment's runs (a shared
    pretraining job keyed where it lives, under the experiment that owns it)."""
    return (Path(job.home or root), *_stage(job))


def policy_kind(job: Job) -> str:
    """The policy a PPO job trains: train's --policy; a transfer's source method's kind."""
    if job.args[0] == "train":
        return job.arg("--policy") or "mlp"
    if job.method in IMITATION_ABLATION:
        return "modular"
    if job.method == FINE_TUNED_EXPERT:
        return "mlp"
    return PPO_PRETRAINED.get(job.method, ("modular",))[0]


def ppo_class(job: Job) -> tuple | None:
    """(policy kind, robot, task, envs, rollout steps, minibatches) of a PPO job: jobs whose
    updates cost alike, whichever method runs them; None for an imitation."""
    if job.args[0] not in ("train", "transfer"):
        return None
    robot = job.args[1] if job.args[0] == "train" else job.arg("--to")
    shape = tuple(job.arg(flag) for flag in ("--num-envs", "--num-steps", "--minibatches"))
    return (policy_kind(job), robot, job.arg("--task"), *(int(n) if n else None for n in shape))


def ppo_updates(job: Job) -> int:
    """The PPO updates a job's planned steps take."""
    envs, steps = int(job.arg("--num-envs")), int(job.arg("--num-steps"))
    return math.ceil(int(job.arg("--steps")) / (envs * steps))


def _unit_cost(root: Path, job: Job) -> tuple[tuple, int] | None:
    """(class, units) for CostModel's second guess: a PPO job's ppo_class and updates; an
    imitation's experiment (any method: the ablations' imitations cost about MeMo's) and DAgger
    iterations; None for a job that names no length."""
    cls = ppo_class(job)
    if cls is not None:
        return (cls, ppo_updates(job)) if None not in cls and job.arg("--steps") else None
    iterations = job.arg("--iterations")
    return (("imitate", Path(job.home or root)), int(iterations)) if iterations else None


ANY_IMITATION = ("imitate", None)  # CostModel.per_unit: the finished imitations of every experiment


def measured_key(cls: tuple) -> str:
    """A ppo_class's name in a measured-updates file (benchmarks/matrix_cost.py --measured:
    CPU seconds of one update, measured): policy, robot and task by their stems."""
    kind, robot, task, envs, steps, minibatches = cls
    return f"{kind} {Path(robot).stem} {Path(task).stem} {envs}x{steps}/{minibatches}"


def read_measured(path: Path | None) -> dict[str, float]:
    """A measured-updates file ({measured_key: CPU s per update}); {} for none."""
    if path is None:
        return {}
    try:
        return {str(k): float(v) for k, v in json.loads(Path(path).read_text()).items()}
    except (OSError, ValueError, AttributeError) as err:
        raise RunError(
            f"--measured {path}: not a file of measured updates ({err}); make it with "
            "benchmarks/matrix_cost.py --measured FILE"
        ) from None


class CostModel:
    """What unfinished jobs will cost, from the finished ones (their done markers' CPU seconds;
    a job finished in one go): a job costs the median of the finished jobs of its experiment,
    method and stage; without any, a PPO job's updates x the median CPU seconds per update of
    the finished jobs of its ppo_class (the same policy, robot, task and rollout, whichever
    method ran them: a frozen-module transfer costs a little less than training the same
    policy), an imitation's iterations x those of the finished imitations of its experiment
    (else of any experiment); without those, with `measured` (CPU seconds of one update per
    ppo_class, measured: read_measured), a PPO job's updates x its class's measured update x
    the median of what finished jobs of its policy kind took against their measured estimate
    (of any kind's, else 1: two timed updates miss what a whole run adds); else no estimate."""

    def __init__(self, measured: dict[str, float] | None = None) -> None:
        self.by_stage: dict[tuple, list[float]] = {}
        self.per_unit: dict[tuple, list[float]] = {}
        self.measured = measured or {}
        self.calibration: dict[str, list[float]] = {}  # policy kind or "all" -> recorded / measured

    def learn(self, root: Path, job: Job, runs: Runs | None = None) -> None:
        """Take a job into account if it finished in one go."""
        cpu = (runs or LocalRuns(root)).finished_cpu_s(job)
        if cpu is None:
            return
        self.by_stage.setdefault(_cost_key(root, job), []).append(cpu)
        unit = _unit_cost(root, job)
        if unit is None:
            return
        self.per_unit.setdefault(unit[0], []).append(cpu / unit[1])
        if unit[0][0] == "imitate":
            self.per_unit.setdefault(ANY_IMITATION, []).append(cpu / unit[1])
        elif measured_key(unit[0]) in self.measured:
            ratio = cpu / (unit[1] * self.measured[measured_key(unit[0])])
            for kind in (policy_kind(job), "all"):
                self.calibration.setdefault(kind, []).append(ratio)

    def cpu_s(self, root: Path, job: Job) -> float | None:
        """The estimated CPU seconds of the whole job, None without anything to go by."""
        same_stage = self.by_stage.get(_cost_key(root, job))
        if same_stage:
            return statistics.median(same_stage)
        unit = _unit_cost(root, job)
        if unit is None:
            return None
        cls, units = unit
        per_unit = self.per_unit.get(cls) or (
            self.per_unit.get(ANY_IMITATION) if cls[0] == "imitate" else None
        )
        if per_unit:
            return units * statistics.median(per_unit)
        if cls[0] == "imitate" or measured_key(cls) not in self.measured:
            return None
        ratios = self.calibration.get(policy_kind(job)) or self.calibration.get("all") or [1.0]
        return units * self.measured[measured_key(cls)] * statistics.median(ratios)


def job_state(root: Path, job: Job) -> str:
    """One of STATES, from the job's run directory under `root` (LocalRuns.state)."""
    return LocalRuns(root).state(job)


def _begun(name: str, root: Path, job: Job, state: str, runs: Runs) -> tuple[str, float]:
    """(the progress line of an unfinished job, "" for one not begun; the share of it left): how
    far a running, interrupted or failed job got, and a failed one's error."""
    if state not in ("running", "interrupted", "failed"):
        return "", 1.0
    done, total, unit = job_steps(root, job, runs)
    line = _progress(name, done, total, unit) if state != "failed" or done else name
    line += {"running": " (running)", "interrupted": "", "failed": f" (failed: {runs.failure(job)})"}[state]
    return line, _share_left(done, total)


def counts_text(counts: dict[str, int]) -> str:
    """'3 done, 1 running, 0 interrupted, 2 not started', with ', N failed' when any failed."""
    failed = f", {counts['failed']} failed" if counts["failed"] else ""
    return (f"{counts['done']} done, {counts['running']} running, {counts['interrupted']} interrupted"
            f"{failed}, {counts['new']} not started")  # fmt: skip


def experiment_status(
    spec: ExperimentSpec,
    scale: str,
    root: Path,
    runs: Runs | None = None,
    measured: dict[str, float] | None = None,
) -> dict[str, MethodStatus]:
    """method ("expert" for the experts) -> its jobs' states and estimated CPU time left, in the
    spec's order. `runs`: where the facts are read (default: the run directories under `root`);
    `measured`: CostModel's measured updates."""
    runs = runs or LocalRuns(root)
    out: dict[str, MethodStatus] = {}
    costs = CostModel(measured)
    left: list[tuple[Job, float]] = []  # unfinished jobs, the share of each still to run
    for job in plan(spec, scale, root):
        state = runs.state(job)
        entry = out.setdefault(job.method or "expert", MethodStatus())
        entry.counts[state] += 1
        if state == "done":
            costs.learn(root, job, runs)
            continue
        line, share = _begun(job.name, root, job, state, runs)
        if line:
            entry.progress.append(line)
        left.append((job, share))
    for job, share in left:
        out[job.method or "expert"].left.add(costs.cpu_s(root, job), share)
    order = ["expert", *spec.methods]
    return dict(sorted(out.items(), key=lambda kv: order.index(kv[0]) if kv[0] in order else len(order)))


def status_lines(
    spec: ExperimentSpec,
    scale: str,
    root: Path,
    runs: Runs | None = None,
    measured: dict[str, float] | None = None,
    cores: int = os.cpu_count() or 1,
) -> list[str]:
    """The status of one experiment: its totals (and the time left on `cores`, this machine's
    by default), then a line per method and each begun job's progress."""
    runs = runs or LocalRuns(root)
    by = experiment_status(spec, scale, root, runs, measured)
    total = {s: sum(m.counts[s] for m in by.values()) for s in STATES}
    left = sum((m.left for m in by.values()), Estimate())
    lines = [
        f"{spec.name} ({scale}, {runs.where()}): {counts_text(total)}"
        + ("" if total["done"] == sum(total.values()) else f"; {left.text()}{left.hours_text(cores)}"),
    ]
    for method, m in by.items():
        c = m.counts
        unfinished = sum(c.values()) - c["done"]
        failed = f" {c['failed']:>3} failed" if c["failed"] else ""
        lines.append(
            f"  {method:<18} {c['done']:>3} done {c['running']:>3} running {c['interrupted']:>3} interrupted"
            f"{failed} {c['new']:>3} not started" + (f"   {m.left.text()}" if unfinished else "")
        )
        lines += [f"    {p}" for p in m.progress]
    return lines


def matrix_status_lines(
    titles: list[str],
    planned: list,
    runs: Path,
    measured: dict[str, float] | None = None,
    cores: int = os.cpu_count() or 1,
) -> list[str]:
    """`memo experiment matrix FILE --status`: per stage (its title and, from
    runner.plan_stages, the jobs it selects), how many are done, running, interrupted, failed and
    not started, the CPU time its unfinished jobs have left (CostModel, from the finished jobs of
    whichever matrix stage ran them), and how far each begun one is; then the whole matrix's. A job several stages select
    counts under the first, as the matrix runs it."""
    jobs_of = [[(root, job) for _spec, root, jobs in specs for job in jobs] for specs in planned]
    costs = CostModel(measured)
    for root, job in dict((job_dir(r, j), (r, j)) for stage in jobs_of for r, j in stage).values():
        costs.learn(root, job)
    seen: set[Path] = set()
    lines, whole = [], Estimate()
    for i, (title, stage) in enumerate(zip(titles, jobs_of, strict=True), 1):
        counts, begun, left = dict.fromkeys(STATES, 0), [], Estimate()
        for root, job in stage:
            where = job_dir(root, job)
            if where in seen:
                continue
            seen.add(where)
            state = job_state(root, job)
            counts[state] += 1
            if state == "done":
                continue
            name = str(where.relative_to(runs)) if where.is_relative_to(runs) else job.name
            line, share = _begun(name, root, job, state, LocalRuns(root))
            if line:
                begun.append(line)
            for estimate in (left, whole):
                estimate.add(costs.cpu_s(root, job), share)
        unfinished = sum(counts.values()) - counts["done"]
        lines.append(
            f"stage {i}/{len(titles)}: {title}: {counts_text(counts)}"
            + (f"; {left.text()}" if unfinished else "")
        )
        lines += [f"  {b}" for b in begun]
    if whole.estimated or whole.unknown:
        measure = (
            " (--measured FILE prices them: benchmarks/matrix_cost.py makes it)" if whole.unknown else ""
        )
        lines.append(f"the whole matrix: {whole.text()}{whole.hours_text(cores)}{measure}")
    return lines
