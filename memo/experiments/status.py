"""`memo experiment status SPEC... [--runs DIR]`: how far each experiment is, without running
anything: per spec and method, how many of its jobs are done, running (a process holds the job's
lock: memo.experiments.runner's job_running), interrupted (a checkpoint to resume from) or not
started, read from the run directories (memo.experiments.runner's job_status), and how far each
running or interrupted job got. A job shared with another experiment (pretraining_from) is
listed under each spec that plans it, where it lives. `memo experiment matrix FILE --status`
says the same per stage of a matrix file (matrix_status_lines).

It also estimates the CPU time left: each unfinished job costs what the finished jobs of the same
method and stage (its pretraining, or its transfer to the same target) took, by their done
markers' CPU seconds (a job finished in one go; a resumed one recorded only its last part),
less the share an interrupted job has done. A job with no such finished job has no estimate and
is counted as such (benchmarks/matrix_cost.py measures those)."""

from __future__ import annotations

import json
import statistics
from dataclasses import dataclass, field
from pathlib import Path

from memo.experiments.plan import Job, job_dir, plan
from memo.experiments.runner import DONE_MARKER, job_running, job_status
from memo.experiments.spec import ExperimentSpec

STATES = ("done", "running", "interrupted", "new")


@dataclass
class MethodStatus:
    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(STATES, 0))
    progress: list[str] = field(default_factory=list)  # begun jobs: "<name> at <done> of <total> <unit>"
    left_cpu_s: float = 0.0  # estimated CPU seconds of its unfinished jobs that have an estimate
    estimated: int = 0  # unfinished jobs with a finished job of their method and stage to go by
    no_estimate: int = 0  # unfinished jobs without


def job_steps(root: Path, job: Job) -> tuple[int, int | None, str]:
    """(done, planned or None, unit) of a begun job, from its checkpoint (0 before its first):
    env steps of a PPO job, DAgger iterations of an imitation."""
    from memo.runs import RunDir, read_checkpoint

    imitation = job.args[0] == "imitate"
    key, flag, unit = (
        ("iteration", "--iterations", "iterations") if imitation else ("global_step", "--steps", "steps")
    )
    run = RunDir(job_dir(root, job))
    done = int(read_checkpoint(run.latest).get(key, 0)) if run.has_checkpoint() else 0
    total = job.arg(flag)
    return done, None if total is None else int(total), unit


def share_left(root: Path, job: Job) -> float:
    """The share of a job's planned steps (an imitation's iterations) still to run, by its last
    checkpoint: 1.0 for a job not begun or without a planned total."""
    done, total, _ = job_steps(root, job)
    return _share_left(done, total)


def _share_left(done: int, total: int | None) -> float:
    return 1.0 - min(done / total, 1.0) if total else 1.0


def _progress(name: str, done: int, total: int | None, unit: str) -> str:
    """'<name> at <done> of <total> <unit>' for a begun job."""
    return f"{name} at {done:,}" + (f" of {total:,} {unit}" if total else f" {unit}")


def _stage(job: Job) -> tuple[str, str]:
    """(method, "pretrain" or "transfer/<target>"): jobs that cost alike."""
    parts = job.name.split("/")
    return job.method or "expert", parts[0] if parts[0] == "pretrain" else "/".join(parts[:2])


def _finished_cpu_s(root: Path, job: Job) -> float | None:
    """The CPU seconds of a job finished in one go (its done marker), else None."""
    try:
        marker = json.loads((job_dir(root, job) / DONE_MARKER).read_text())
    except (OSError, ValueError):
        return None
    ok = marker.get("ok") and not marker.get("resumed") and marker.get("cpu_s", 0) > 0
    return float(marker["cpu_s"]) if ok else None


def job_state(root: Path, job: Job) -> str:
    """One of STATES: a job killed before its first checkpoint (stillborn) is "new" (it starts
    over); an unfinished one whose lock a process holds is "running"."""
    status = job_status(root, job)
    state = "new" if status == "stillborn" else status
    return "running" if state != "done" and job_running(root, job) else state


def experiment_status(spec: ExperimentSpec, scale: str, root: Path) -> dict[str, MethodStatus]:
    """method ("expert" for the experts) -> its jobs' states and estimated CPU time left, in the
    spec's order."""
    out: dict[str, MethodStatus] = {}
    costs: dict[tuple[str, str], list[float]] = {}
    left: list[tuple[Job, float]] = []  # unfinished jobs, the share of each still to run
    for job in plan(spec, scale, root):
        state = job_state(root, job)
        entry = out.setdefault(job.method or "expert", MethodStatus())
        entry.counts[state] += 1
        if state == "done":
            cpu = _finished_cpu_s(root, job)
            if cpu is not None:
                costs.setdefault(_stage(job), []).append(cpu)
            continue
        share = 1.0
        if state in ("running", "interrupted"):
            done, total, unit = job_steps(root, job)
            entry.progress.append(
                _progress(job.name, done, total, unit) + " (running)" * (state == "running")
            )
            share = _share_left(done, total)
        left.append((job, share))
    for job, share in left:
        entry, samples = out[job.method or "expert"], costs.get(_stage(job))
        if samples:
            entry.left_cpu_s += share * statistics.median(samples)
            entry.estimated += 1
        else:
            entry.no_estimate += 1
    order = ["expert", *spec.methods]
    return dict(sorted(out.items(), key=lambda kv: order.index(kv[0]) if kv[0] in order else len(order)))


def _left(cpu_s: float, estimated: int, unknown: int) -> str:
    """'~1.2 core-h left for 5 jobs, 3 without an estimate'."""

    def jobs(n: int) -> str:
        return f"{n} job{'s' * (n != 1)}"

    parts = [f"~{cpu_s / 3600:.1f} core-h left for {jobs(estimated)}"] if estimated else []
    if unknown:
        parts.append(f"{jobs(unknown) if not estimated else unknown} without an estimate")
    return ", ".join(parts)


def status_lines(spec: ExperimentSpec, scale: str, root: Path) -> list[str]:
    by = experiment_status(spec, scale, root)
    total = {s: sum(m.counts[s] for m in by.values()) for s in STATES}
    cpu_s = sum(m.left_cpu_s for m in by.values())
    estimated, unknown = sum(m.estimated for m in by.values()), sum(m.no_estimate for m in by.values())
    lines = [
        f"{spec.name} ({scale}, {root}): {total['done']} done, {total['running']} running, "
        f"{total['interrupted']} interrupted, {total['new']} not started"
        + ("" if total["done"] == sum(total.values()) else f"; {_left(cpu_s, estimated, unknown)}"),
    ]
    for method, m in by.items():
        c = m.counts
        unfinished = c["running"] + c["interrupted"] + c["new"]
        lines.append(
            f"  {method:<18} {c['done']:>3} done {c['running']:>3} running {c['interrupted']:>3} interrupted "
            f"{c['new']:>3} not started"
            + (f"   {_left(m.left_cpu_s, m.estimated, m.no_estimate)}" if unfinished else "")
        )
        lines += [f"    {p}" for p in m.progress]
    return lines


def matrix_status_lines(titles: list[str], planned: list, runs: Path) -> list[str]:
    """`memo experiment matrix FILE --status`: per stage (its title and, from
    runner.plan_stages, the jobs it selects), how many are done, running, interrupted and not
    started, and how far each begun one is; a job several stages select counts under the first,
    as the matrix runs it."""
    seen: set[Path] = set()
    lines = []
    for i, (title, specs) in enumerate(zip(titles, planned, strict=True), 1):
        counts, begun = dict.fromkeys(STATES, 0), []
        for _spec, root, jobs in specs:
            for job in jobs:
                where = job_dir(root, job)
                if where in seen:
                    continue
                seen.add(where)
                state = job_state(root, job)
                counts[state] += 1
                if state in ("running", "interrupted"):
                    name = str(where.relative_to(runs)) if where.is_relative_to(runs) else job.name
                    begun.append(_progress(name, *job_steps(root, job)) + " (running)" * (state == "running"))
        lines.append(
            f"stage {i}/{len(titles)}: {title}: {counts['done']} done, {counts['running']} running, "
            f"{counts['interrupted']} interrupted, {counts['new']} not started"
        )
        lines += [f"  {b}" for b in begun]
    return lines
