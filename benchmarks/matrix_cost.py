"""What an experiment matrix costs in core-hours: what its finished jobs took, what the rest will.

    .venv/bin/python benchmarks/matrix_cost.py [SPEC ...] [--matrix experiments/matrix/all.yaml]
        [--scale cpu] [--runs runs/experiments] [--out FILE.md]

Every spec (default: the matrix's, else experiments/*.yaml) is planned at the scale with its
runs in RUNS/<name>/<scale>; a job shared by several specs (pretraining_from) is counted once.
With --matrix, a table per stage too: the jobs each stage of the matrix file still queues (in
the order `memo experiment matrix` runs them, each job under the first stage that selects it)
and the core-hours they have left.
  begun jobs      a job interrupted or running counts in full in the total and, in what is
                  left, only for the share of its planned steps (iterations) its last checkpoint
                  has not reached
  finished jobs   the CPU seconds their done marker recorded (the `memo` process and its threads);
                  a job resumed across sessions recorded its last try's only, so it is
                  estimated as an unfinished one (below) and counted as finished
  PPO jobs        (train, transfer) updates x the CPU seconds of one update, measured here: one
                  warm-up update, then one timed, through `memo train`'s per-update code
                  (benchmarks/train_speed.py's memo_run), one torch and one physics thread as
                  the experiment runner sets them; one measurement per (policy, robot, task,
                  rollout, minibatches). A transfer is measured as a training run of the same
                  policy on the target: an upper bound for the modular methods, whose frozen
                  modules need no weight gradients, the cost itself for the graph baselines
                  (they fine-tune everything).
  imitation jobs  the median CPU seconds of the finished imitation jobs of the same train robot
                  (a DAgger iteration is cheap next to PPO: ~50 s of a whole job); else of all.
  calibration     a PPO estimate is scaled by what the finished jobs of its policy kind took
                  against their own estimates (the median ratio; a kind with none finished
                  takes the median over all): two timed updates miss what a whole run adds
                  (a robot that walks makes more contacts, two jobs share the memory bus, the
                  CPU may not be the one measured on).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MEMO_THREADS", "1")  # as each experiment job runs

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from memo.experiments import load_experiment  # noqa: E402
from memo.experiments.matrix import load_matrix  # noqa: E402
from memo.experiments.plan import Job, job_dir, plan  # noqa: E402
from memo.experiments.runner import DONE_MARKER, plan_stages, queue_stages  # noqa: E402
from memo.experiments.status import (  # noqa: E402
    measured_key,
    policy_kind,
    ppo_class,
    ppo_updates,
    read_measured,
    share_left,
)


def finished(root: Path, job: Job) -> bool:
    return (job_dir(root, job) / DONE_MARKER).is_file()


def finished_cpu(root: Path, job: Job) -> float | None:
    """What a finished job's marker recorded; None when unfinished or resumed (its last try's)."""
    import json

    marker = job_dir(root, job) / DONE_MARKER
    if not marker.is_file():
        return None
    record = json.loads(marker.read_text())
    return None if record.get("resumed") else float(record["cpu_s"])


def update_cpu_seconds(cls: tuple, workdir: Path) -> float:
    """CPU seconds of one PPO update of class `cls`, after a warm-up update."""
    from train_speed import memo_run

    kind, robot, task, num_envs, num_steps, minibatches = cls
    contestant = memo_run(robot, task, kind, num_envs, num_steps, minibatches, 10**9, workdir)
    try:
        contestant.run()  # warm-up: first-call allocations, numba caches
        start = time.process_time()
        contestant.run()
        return time.process_time() - start
    finally:
        contestant.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("specs", nargs="*", type=Path)
    ap.add_argument("--scale", default="cpu")
    ap.add_argument("--runs", type=Path, default=Path("runs/experiments"))
    ap.add_argument("--out", type=Path, default=None, help="also write the tables to this Markdown file")
    ap.add_argument(
        "--measured",
        type=Path,
        default=None,
        help="JSON of per-update measurements: read (a class in it is not measured again) and updated",
    )
    ap.add_argument("--matrix", type=Path, default=None, help="also a table per stage of this matrix file")
    args = ap.parse_args()
    grid = load_matrix(args.matrix) if args.matrix is not None else None
    paths = args.specs or ([] if grid else sorted((ROOT / "experiments").glob("*.yaml")))
    if grid is not None:  # every spec of its stages is planned, so each queued job has its estimate
        paths = list(dict.fromkeys(p.resolve() for p in [*paths, *_matrix_spec_paths(grid)]))
    # Specs that pretrain their own first: a shared pretraining job counts under its owner.
    specs = sorted((load_experiment(p) for p in paths), key=lambda s: s.pretraining_from is not None)

    seen: set[Path] = set()
    by_spec: dict[str, list[tuple[Job, Path]]] = {}
    for spec in specs:
        root = (args.runs / spec.name / args.scale).absolute()
        for job in plan(spec, args.scale, root):
            where = job_dir(root, job)
            if where not in seen:  # shared pretraining: counted with the first spec that plans it
                seen.add(where)
                by_spec.setdefault(spec.name, []).append((job, root))

    imitation_done: dict[str, list[float]] = {}
    for jobs in by_spec.values():
        for job, root in jobs:
            cpu = finished_cpu(root, job)
            if job.args[0] == "imitate" and cpu is not None:  # whole imitations only
                imitation_done.setdefault(_imitation_home(job, root), []).append(cpu)
    all_imitations = [c for cs in imitation_done.values() for c in cs]

    classes = sorted({ppo_class(j) for jobs in by_spec.values() for j, r in jobs
                      if j.args[0] != "imitate" and finished_cpu(r, j) is None})  # fmt: skip
    cache = _read_measured(args.measured)
    per_update: dict[tuple, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i, cls in enumerate(classes):
            if measured_key(cls) in cache:
                per_update[cls] = cache[measured_key(cls)]
                continue
            per_update[cls] = cache[measured_key(cls)] = update_cpu_seconds(cls, Path(tmp) / f"c{i}")
            _write_measured(args.measured, cache)
            print(f"[{i + 1}/{len(classes)}] {cls[0]:<9} {Path(cls[1]).stem:<14} {Path(cls[2]).stem:<18} "
                  f"{cls[3]}x{cls[4]}/{cls[5]}: {per_update[cls]:.1f} CPU s per update", flush=True)  # fmt: skip

    all_jobs = [pair for jobs in by_spec.values() for pair in jobs]
    for job, _root in all_jobs:  # a resumed finished job is estimated too: its class is needed
        if (
            job.args[0] != "imitate"
            and ppo_class(job) not in per_update
            and measured_key(ppo_class(job)) in cache
        ):
            per_update[ppo_class(job)] = cache[measured_key(ppo_class(job))]
    factors = calibration(all_jobs, cache)
    scaled = ", ".join(f"{k} x{r:.2f} ({n} jobs)" for k, (r, n) in sorted(factors.items()))
    lines = [
        f"Core-hours at the `{args.scale}` scale (`benchmarks/matrix_cost.py`, runs in {args.runs}): "
        "finished jobs as recorded, the rest estimated (see the script's docstring).",
        "",
        f"The estimates are the measured updates below scaled by what the finished jobs of each "
        f"policy kind took against theirs (median ratio): {scaled or 'no finished job'}; a kind "
        "without finished jobs takes `all`'s.",
        "",
        "| experiment | jobs | finished | finished core-h | remaining core-h (est.) | total core-h |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    grand = np.zeros(2)
    by_method: dict[str, float] = {}
    left_of: dict[Path, float] = {}  # unfinished job's directory -> its CPU seconds still to run
    for name, jobs in by_spec.items():
        done, left, n_done, whole = 0.0, 0.0, 0, 0.0
        for job, root in jobs:
            cpu = finished_cpu(root, job)
            if cpu is None:
                cpu = _estimate(job, root, imitation_done, all_imitations, per_update, factors)
            if finished(root, job):
                done, n_done = done + cpu, n_done + 1
            else:
                where = job_dir(root, job)
                left_of[where] = cpu * share_left(root, job)
                left += left_of[where]
            whole += cpu
            method = job.method or "expert"  # the expert's jobs carry no method
            by_method[method] = by_method.get(method, 0.0) + cpu
        grand += (done, left)
        lines.append(f"| {name} | {len(jobs)} | {n_done} | {done / 3600:.1f} | {left / 3600:.1f} | "
                     f"{whole / 3600:.1f} |")  # fmt: skip
    grand_total = sum(by_method.values())
    lines.append(
        f"| **all** | | | {grand[0] / 3600:.1f} | {grand[1] / 3600:.1f} | **{grand_total / 3600:.1f}** |"
    )
    if grid is not None:
        lines += ["", *stage_lines(grid, args.scale, args.runs, left_of)]
    lines += ["", "By method (pretraining and transfers, finished and to come):", "", "| method | core-h |"]
    lines += ["| --- | --- |"] + [
        f"| {m} | {c / 3600:.1f} |" for m, c in sorted(by_method.items(), key=lambda kv: -kv[1])
    ]
    lines += [
        "",
        "| policy | robot | task | rollout / minibatches | CPU s per update |",
        "| --- | --- | --- | --- | --- |",
    ]
    lines += [f"| {c[0]} | {Path(c[1]).stem} | {Path(c[2]).stem} | {c[3]}x{c[4]} / {c[5]} | {s:.1f} |"
              for c, s in per_update.items()]  # fmt: skip
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out is not None:
        args.out.write_text(text)


def stage_lines(grid, scale: str, runs: Path, left_of: dict[Path, float]) -> list[str]:
    """Per stage of the matrix: the jobs it still queues and their core-hours left."""
    queued = queue_stages(grid.stages, plan_stages(grid.stages, scale, runs))
    lines = [
        "By stage of the matrix (what `memo experiment matrix` runs next, stage by stage):",
        "",
        "| stage | jobs to run | remaining core-h (est.) |",
        "| --- | --- | --- |",
    ]
    for i, (stage, jobs) in enumerate(zip(grid.stages, queued, strict=True), 1):
        left = sum(left_of[q.key] for q in jobs)  # every queued job is unfinished: in left_of
        lines.append(f"| {i}. {stage.title} | {len(jobs)} | {left / 3600:.1f} |")
    return lines


def _matrix_spec_paths(grid) -> list[Path]:
    """The spec files of a matrix's stages, each once."""
    return list(dict.fromkeys(Path(spec.source) for stage in grid.stages for spec in stage.specs))


def calibration(jobs: list[tuple[Job, Path]], cache: dict[str, float]) -> dict[str, tuple[float, int]]:
    """policy kind (and "all") -> (median of recorded / estimated CPU, jobs) over the finished,
    never resumed PPO jobs whose class has a measurement."""
    ratios: dict[str, list[float]] = {}
    for job, root in jobs:
        cpu = finished_cpu(root, job)
        if job.args[0] == "imitate" or cpu is None or measured_key(ppo_class(job)) not in cache:
            continue
        ratio = cpu / (ppo_updates(job) * cache[measured_key(ppo_class(job))])
        for name in (policy_kind(job), "all"):
            ratios.setdefault(name, []).append(ratio)
    return {k: (float(np.median(v)), len(v)) for k, v in ratios.items()}


def _estimate(job: Job, root: Path, imitation_done: dict, all_imitations: list, per_update: dict,
              factors: dict) -> float:  # fmt: skip
    """CPU seconds of a job without a whole recorded time: an imitation's, the median of the
    finished ones of its train robot; a PPO job's, its updates x one measured update x its
    kind's calibration."""
    if job.args[0] == "imitate":
        return float(np.median(imitation_done.get(_imitation_home(job, root)) or all_imitations or [60.0]))
    factor = factors.get(policy_kind(job), factors.get("all", (1.0, 0)))[0]
    return ppo_updates(job) * per_update[ppo_class(job)] * factor


def _read_measured(path: Path | None) -> dict[str, float]:
    return read_measured(path) if path is not None and path.is_file() else {}


def _write_measured(path: Path | None, cache: dict[str, float]) -> None:
    import json

    from memo.runs import atomic_write_text

    if path is not None:
        atomic_write_text(path, json.dumps(cache, indent=1, sort_keys=True))


def _imitation_home(job: Job, root: Path) -> str:
    """The train robot of an imitation job: its expert's run directory's parent experiment."""
    return str(Path(job.arg("--expert")).parents[2])


if __name__ == "__main__":
    main()
