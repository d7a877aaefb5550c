"""What an experiment matrix costs in core-hours: what its finished jobs took, what the rest will.

    .venv/bin/python benchmarks/matrix_cost.py [SPEC ...] [--scale cpu] [--runs runs/experiments]
        [--out FILE.md]

Every spec (default: experiments/*.yaml) is planned at the scale with its runs in
RUNS/<name>/<scale>; a job shared by several specs (pretraining_from) is counted once.
  finished jobs   the CPU seconds their done marker recorded (the `memo` process and its threads)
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
"""

from __future__ import annotations

import argparse
import math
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
from memo.experiments.plan import IMITATION_ABLATION, Job, job_dir, plan  # noqa: E402
from memo.experiments.runner import DONE_MARKER  # noqa: E402
from memo.experiments.spec import PPO_PRETRAINED  # noqa: E402


def _arg(job: Job, flag: str) -> str:
    return job.args[job.args.index(flag) + 1]


def policy_kind(job: Job) -> str:
    """The policy a PPO job trains: train's --policy; a transfer's source method's kind."""
    if job.args[0] == "train":
        return _arg(job, "--policy")
    if job.method in IMITATION_ABLATION:
        return "modular"
    return PPO_PRETRAINED.get(job.method, ("modular",))[0]


def ppo_class(job: Job) -> tuple:
    robot = job.args[1] if job.args[0] == "train" else _arg(job, "--to")
    return (policy_kind(job), robot, _arg(job, "--task"), int(_arg(job, "--num-envs")),
            int(_arg(job, "--num-steps")), int(_arg(job, "--minibatches")))  # fmt: skip


def updates(job: Job) -> int:
    return math.ceil(
        int(_arg(job, "--steps")) / (int(_arg(job, "--num-envs")) * int(_arg(job, "--num-steps")))
    )


def finished_cpu(root: Path, job: Job) -> float | None:
    import json

    marker = job_dir(root, job) / DONE_MARKER
    return float(json.loads(marker.read_text())["cpu_s"]) if marker.is_file() else None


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
    args = ap.parse_args()
    paths = args.specs or sorted((ROOT / "experiments").glob("*.yaml"))
    specs = [load_experiment(p) for p in paths]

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
            if job.args[0] == "imitate" and cpu is not None:
                imitation_done.setdefault(_imitation_home(job, root), []).append(cpu)
    all_imitations = [c for cs in imitation_done.values() for c in cs]

    classes = sorted({ppo_class(j) for jobs in by_spec.values() for j, r in jobs
                      if j.args[0] != "imitate" and finished_cpu(r, j) is None})  # fmt: skip
    per_update: dict[tuple, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i, cls in enumerate(classes):
            per_update[cls] = update_cpu_seconds(cls, Path(tmp) / f"c{i}")
            print(f"[{i + 1}/{len(classes)}] {cls[0]:<9} {Path(cls[1]).stem:<14} {Path(cls[2]).stem:<18} "
                  f"{cls[3]}x{cls[4]}/{cls[5]}: {per_update[cls]:.1f} CPU s per update", flush=True)  # fmt: skip

    lines = [
        f"Core-hours at the `{args.scale}` scale (`benchmarks/matrix_cost.py`, runs in {args.runs}): "
        "finished jobs as recorded, the rest estimated (see the script's docstring).",
        "",
        "| experiment | jobs | finished | finished core-h | remaining core-h (est.) | total core-h |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    grand = np.zeros(2)
    for name, jobs in by_spec.items():
        done, left, n_done = 0.0, 0.0, 0
        for job, root in jobs:
            cpu = finished_cpu(root, job)
            if cpu is not None:
                done, n_done = done + cpu, n_done + 1
            elif job.args[0] == "imitate":
                seen_here = imitation_done.get(_imitation_home(job, root)) or all_imitations or [60.0]
                left += float(np.median(seen_here))
            else:
                left += updates(job) * per_update[ppo_class(job)]
        grand += (done, left)
        lines.append(f"| {name} | {len(jobs)} | {n_done} | {done / 3600:.1f} | {left / 3600:.1f} | "
                     f"{(done + left) / 3600:.1f} |")  # fmt: skip
    lines.append(
        f"| **all** | | | {grand[0] / 3600:.1f} | {grand[1] / 3600:.1f} | **{grand.sum() / 3600:.1f}** |"
    )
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


def _imitation_home(job: Job, root: Path) -> str:
    """The train robot of an imitation job: its expert's run directory's parent experiment."""
    return str(Path(_arg(job, "--expert")).parents[2])


if __name__ == "__main__":
    main()
