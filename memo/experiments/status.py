"""`memo experiment status SPEC... [--runs DIR]`: how far each experiment is, without running
anything: per spec and method, how many of its jobs are done, interrupted (a checkpoint to resume
from, and how far it got) or not started, read from the run directories (memo.experiments.runner's
job_status). A job shared with another experiment (pretraining_from) is listed under each spec
that plans it, where it lives."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from memo.experiments.plan import Job, job_dir, plan
from memo.experiments.runner import job_status
from memo.experiments.spec import ExperimentSpec

STATES = ("done", "interrupted", "new")


@dataclass
class MethodStatus:
    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(STATES, 0))
    progress: list[str] = field(default_factory=list)  # interrupted jobs: "name (step / total)"


def _progress(root: Path, job: Job) -> str:
    """'<name> at <step> of <total> steps' for an interrupted PPO job (from its checkpoint)."""
    from memo.runs import RunDir, read_checkpoint

    run = RunDir(job_dir(root, job))
    step = int(read_checkpoint(run.latest).get("global_step", 0))
    total = job.arg("--steps")
    return f"{job.name} at {step:,}" + (f" of {int(total):,} steps" if total else " steps")


def experiment_status(spec: ExperimentSpec, scale: str, root: Path) -> dict[str, MethodStatus]:
    """method ("expert" for the experts) -> its jobs' states, in the spec's order."""
    out: dict[str, MethodStatus] = {}
    for job in plan(spec, scale, root):
        status = job_status(root, job)
        state = "new" if status == "stillborn" else status
        entry = out.setdefault(job.method or "expert", MethodStatus())
        entry.counts[state] += 1
        if state == "interrupted":
            entry.progress.append(_progress(root, job))
    order = ["expert", *spec.methods]
    return dict(sorted(out.items(), key=lambda kv: order.index(kv[0]) if kv[0] in order else len(order)))


def status_lines(spec: ExperimentSpec, scale: str, root: Path) -> list[str]:
    by = experiment_status(spec, scale, root)
    total = {s: sum(m.counts[s] for m in by.values()) for s in STATES}
    lines = [
        f"{spec.name} ({scale}, {root}): {total['done']} done, {total['interrupted']} interrupted, "
        f"{total['new']} not started",
    ]
    for method, m in by.items():
        c = m.counts
        lines.append(
            f"  {method:<18} {c['done']:>3} done {c['interrupted']:>3} interrupted {c['new']:>3} not started"
        )
        lines += [f"    {p}" for p in m.progress]
    return lines
