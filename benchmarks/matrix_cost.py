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


def policy_kind(job: Job) -> str:
    """The policy a PPO job trains: train's --policy; a transfer's source method's kind."""
    if job.args[0] == "train":
        return job.arg("--policy")
    if job.method in IMITATION_ABLATION:
        return "modular"
    return PPO_PRETRAINED.get(job.method, ("modular",))[0]


def ppo_class(job: Job) -> tuple:
    robot = job.args[1] if job.args[0] == "train" else job.arg("--to")
    return (policy_kind(job), robot, job.arg("--task"), int(job.arg("--num-envs")),
            int(job.arg("--num-steps")), int(job.arg("--minibatches")))  # fmt: skip


def updates(job: Job) -> int:
    return math.ceil(int(job.arg("--steps")) / (int(job.arg("--num-envs")) * int(job.arg("--num-steps"))))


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
    ap.add_argument(
        "--measured",
        type=Path,
        default=None,
        help="JSON of per-update measurements: read (a class in it is not measured again) and updated",
    )
    args = ap.parse_args()
    paths = args.specs or sorted((ROOT / "experiments").glob("*.yaml"))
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
            if job.args[0] == "imitate" and cpu is not None:
                imitation_done.setdefault(_imitation_home(job, root), []).append(cpu)
    all_imitations = [c for cs in imitation_done.values() for c in cs]

    classes = sorted({ppo_class(j) for jobs in by_spec.values() for j, r in jobs
                      if j.args[0] != "imitate" and finished_cpu(r, j) is None})  # fmt: skip
    cache = _read_measured(args.measured)
    per_update: dict[tuple, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i, cls in enumerate(classes):
            if _key(cls) in cache:
                per_update[cls] = cache[_key(cls)]
                continue
            per_update[cls] = cache[_key(cls)] = update_cpu_seconds(cls, Path(tmp) / f"c{i}")
            _write_measured(args.measured, cache)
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
    by_method: dict[str, float] = {}
    for name, jobs in by_spec.items():
        done, left, n_done = 0.0, 0.0, 0
        for job, root in jobs:
            cpu = finished_cpu(root, job)
            if cpu is not None:
                done, n_done = done + cpu, n_done + 1
            elif job.args[0] == "imitate":
                seen_here = imitation_done.get(_imitation_home(job, root)) or all_imitations or [60.0]
                cpu = float(np.median(seen_here))
                left += cpu
            else:
                cpu = updates(job) * per_update[ppo_class(job)]
                left += cpu
            method = job.method or "expert"  # the expert's jobs carry no method
            by_method[method] = by_method.get(method, 0.0) + cpu
        grand += (done, left)
        lines.append(f"| {name} | {len(jobs)} | {n_done} | {done / 3600:.1f} | {left / 3600:.1f} | "
                     f"{(done + left) / 3600:.1f} |")  # fmt: skip
    lines.append(
        f"| **all** | | | {grand[0] / 3600:.1f} | {grand[1] / 3600:.1f} | **{grand.sum() / 3600:.1f}** |"
    )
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


def _key(cls: tuple) -> str:
    """A measurement's name in the --measured file: policy, robot and task by their stems."""
    kind, robot, task, envs, steps, minibatches = cls
    return f"{kind} {Path(robot).stem} {Path(task).stem} {envs}x{steps}/{minibatches}"


def _read_measured(path: Path | None) -> dict[str, float]:
    import json

    return json.loads(path.read_text()) if path is not None and path.is_file() else {}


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
