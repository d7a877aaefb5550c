"""`memo experiment robustness`: every finished transfer run's final policy, evaluated with no
further training under sensor noise, missing joint velocities, weak motors and broken joints.

The reviewers asked how the transferred controllers cope with what a real robot brings (seed/:
"sensor noise, not having access to joint velocity measurements, actuator limits"; the paper
itself broke 7 of the 12-leg centipede's 70 joints). The conditions are fixed here, named in
the table's header, so every experiment reads the same way:

- clean: the task as the run trained on it.
- sensor noise: Gaussian noise of std OBS_NOISE_STD on every raw observation entry that varied
  in training (before the run's frozen normaliser): the same noise in sensor units on every
  robot. Not on the entries that never varied (memo.evaluate.varying_entries: structural
  constants, such as a module's first body's offset from itself), which the normaliser's
  1 / std (its eps 1e-8: x 500) would turn into its clip, +-10 (until 2026-12-23 it did: on the
  centipede 6 -> 12 that noise alone took MeMo from 130 to 46; experiments/noise_sensitivity.py).
- relative obs noise: Gaussian noise of RELATIVE_NOISE_STD of each entry's own std (as the run's
  normaliser measured it), added after normalising: the same proportion on every robot, whatever
  its units (a swimmer's entries are far smaller than a centipede's).
- no joint velocities: every joint's velocity entry reads 0 (the root's velocities stay).
- weak actuators: every actuator at ACTUATOR_STRENGTH of its strength (a motor's gear, a position
  servo's kp and damping: the same target, reached with half the torque).
- broken joints: BROKEN_FRACTION of the target robot's actuated joints (at least one) have no
  actuator (gear 0: the joint swings freely), drawn from its joint names by an RNG seeded with
  the evaluation seed, so every method and seed of a pair loses the same joints.

Which policy: each run's checkpoints/latest.pt, the policy it ended with once its budget was
spent, i.e. what a user deploys (transfer and RL runs keep no best.pt; `memo eval` would take the
same file, but the choice is explicit here). Every run is evaluated deterministically (mean
action) on envs seeded by the same evaluation seed, so methods and seeds meet the same starts.

Each result is cached in its run's directory (ROBUSTNESS_CACHE), keyed by the condition, its
env options, the checkpoint step, the episodes and the evaluation seed: a rerun evaluates only
what is new (a run that trained further, another --episodes or --seed, a changed condition).
Each cached result records the commit it was evaluated at, and the table names those commits:
a result read from the cache is what an earlier commit's code measured.
"""

from __future__ import annotations

import csv
import io
import json
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from memo.errors import RunError
from memo.experiments.plan import Job, plan
from memo.experiments.reporting import commit_line, job_commit, target_title, transfer_groups
from memo.experiments.runner import code_commit, job_status
from memo.experiments.spec import ExperimentSpec
from memo.runs import RunDir, atomic_write_text, read_checkpoint

# Observations are raw (the policy's normaliser comes after the noise). Their entries are of
# order 0.1-1: rotation-matrix entries, joint angles in rad, link offsets in m, velocities; the
# centipede-6 expert's normaliser measured a median per-entry std of 0.22 (joint angles 0.39,
# root height 0.06, joint velocities ~6). A std of 0.05 is a quarter of that median, about 3
# degrees on a joint angle or an orientation entry: a poor encoder or a cheap IMU, enough to
# matter without drowning the signal (0.1 would be half the typical entry's spread).
OBS_NOISE_STD = 0.05
RELATIVE_NOISE_STD = 0.25  # what 0.05 is on the centipede's median entry (std 0.22)
ACTUATOR_STRENGTH = 0.5  # half the torque: a motor under load or a low battery
BROKEN_FRACTION = 0.1  # the paper's 7 of 70 joints of its 12-leg centipede
ROBUSTNESS_CACHE = "robustness.json"
# the commit of a result cached before commits were kept, or evaluated outside a git checkout
UNRECORDED = "unrecorded"
CACHE_FORMAT = 1
CHECKPOINT = "latest"  # memo.runs.load_run_checkpoint's choice: the policy the run ended with
MARKDOWN, CSV_NAME = "ROBUSTNESS.md", "robustness.csv"


@dataclass(frozen=True)
class Condition:
    name: str  # the table's column header
    description: str
    options: dict  # env options merged over the run's
    normalized_noise_std: float = 0.0  # noise after the run's normaliser (memo.evaluate)
    varying_noise_std: float = 0.0  # raw noise on the entries that varied in training (memo.evaluate)


def broken_joints(joints: tuple[str, ...] | list[str], seed: int) -> tuple[str, ...]:
    """BROKEN_FRACTION of `joints` (at least one), drawn by an RNG seeded `seed`, in `joints`' order."""
    joints = tuple(joints)
    if not joints:
        raise RunError("the robot has no actuated joints to break")
    k = max(1, round(BROKEN_FRACTION * len(joints)))
    picked = np.random.default_rng(seed).choice(len(joints), size=k, replace=False)
    return tuple(joints[i] for i in sorted(picked))


def conditions(
    joints: tuple[str, ...] | list[str], seed: int, already: tuple[str, ...] = ()
) -> list[Condition]:
    """The fixed conditions for a target robot with actuated `joints` (partition order);
    `already`: the joints broken on the target as trained (a damaged-robot target), which stay
    broken and are not drawn again."""
    broken = (*already, *broken_joints([j for j in joints if j not in already], seed))
    return [
        Condition("clean", "the task as trained", {}),
        Condition(
            f"sensor noise {OBS_NOISE_STD:g}",
            f"Gaussian noise, std {OBS_NOISE_STD:g}, on every raw observation entry that varied in "
            "training (its std in the run's normaliser at least 0.001), not on structural constants",
            {},
            varying_noise_std=OBS_NOISE_STD,
        ),
        Condition(
            f"obs noise {RELATIVE_NOISE_STD:g} std",
            f"Gaussian noise of {RELATIVE_NOISE_STD:g} of each observation entry's own std (the run's "
            "normaliser's), the same proportion on every robot",
            {},
            RELATIVE_NOISE_STD,
        ),
        Condition(
            "no joint velocities",
            "every joint's velocity entry reads 0",
            {"drop_joint_velocities": True},
        ),
        Condition(
            f"actuators {ACTUATOR_STRENGTH:.0%}",
            f"every actuator at {ACTUATOR_STRENGTH:.0%} strength (motor gear; servo kp and damping)",
            {"actuator_strength": ACTUATOR_STRENGTH},
        ),
        Condition(
            f"broken joints {BROKEN_FRACTION:.0%}",
            f"{BROKEN_FRACTION:.0%} of the target robot's actuated joints (at least one) without an actuator "
            "(gear 0: the joint swings freely), drawn from its joint names by an RNG seeded with the "
            "evaluation seed, the same for every method and seed; named above each table",
            {"broken_joints": list(broken)},
        ),
    ]


def cache_key(condition: Condition, step: int, episodes: int, seed: int) -> str:
    options = json.dumps(condition.options, sort_keys=True)
    relative = (
        f"|normalized_noise={condition.normalized_noise_std:g}" if condition.normalized_noise_std else ""
    )
    varying = f"|varying_noise={condition.varying_noise_std:g}" if condition.varying_noise_std else ""
    return f"{condition.name}|step={step}|episodes={episodes}|seed={seed}|{CHECKPOINT}|{options}{relative}{varying}"


def _read_cache(path: Path) -> dict:
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return {}
    if not isinstance(data, dict) or data.get("format") != CACHE_FORMAT:
        return {}
    results = data.get("results")
    return results if isinstance(results, dict) else {}


@dataclass(frozen=True)
class JobProgress:
    """What one job's evaluation did, for the caller's progress line."""

    name: str
    evaluated: int  # conditions evaluated now
    cached: int  # conditions read from the cache
    wall_s: float
    step: int | None = None
    skipped: str = ""  # why the job was not evaluated ("" when it was)


def _evaluate(run_dir: Path, episodes: int, seed: int, cond: Condition) -> dict:
    from memo.evaluate import evaluate_run

    return evaluate_run(
        run_dir, episodes, seed, options=cond.options, checkpoint=CHECKPOINT,
        normalized_noise_std=cond.normalized_noise_std, varying_noise_std=cond.varying_noise_std,
    )  # fmt: skip


def evaluate_job(
    run_dir: Path, conds: list[Condition], episodes: int, seed: int, commit: str | None = None
) -> tuple[dict[str, dict], int, int]:
    """{condition name: result} of one finished run, from its cache where there; the cache is
    rewritten after each new result (an interrupted call keeps what it evaluated), a new result
    recording `commit`, the code that evaluated it. Also returns (how many were evaluated now,
    the checkpoint's step)."""
    run = RunDir.existing(run_dir)
    step = int(read_checkpoint(run.latest).get("global_step", 0))
    path = run.path / ROBUSTNESS_CACHE
    cache = _read_cache(path)
    out, evaluated = {}, 0
    for cond in conds:
        key = cache_key(cond, step, episodes, seed)
        if key not in cache:
            result = _evaluate(run.path, episodes, seed, cond)
            cache[key] = {**result, "condition": cond.name, "options": cond.options, "eval_seed": seed}
            if commit is not None:
                cache[key]["evaluated_at"] = commit
            atomic_write_text(path, json.dumps({"format": CACHE_FORMAT, "results": cache}, indent=1))
            evaluated += 1
        out[cond.name] = cache[key]
    return out, evaluated, step


@dataclass
class Group:
    """One (variant, robot) pair: its conditions and, per method, each finished seed's results."""

    variant: str
    robot: str
    conditions: list[Condition]
    broken: tuple[str, ...]  # drawn for the broken-joints condition
    n_joints: int
    already: tuple[str, ...] = ()  # broken on the target as trained (spec broken_joints)
    results: dict[str, dict[int, dict[str, dict]]] = field(default_factory=dict)  # method -> seed -> cond
    planned: dict[str, int] = field(default_factory=dict)  # method -> planned seeds
    steps: dict[str, list[int]] = field(default_factory=dict)  # method -> each seed's checkpoint step
    commits: dict[str, int] = field(default_factory=dict)
    evaluated_at: dict[str, int] = field(default_factory=dict)  # commit -> results it evaluated


def _joints(path: Path) -> tuple[str, ...]:
    from memo.envs import load_robot

    return tuple(load_robot(path).partition.joints)


def _status(root: Path, job: Job) -> str:
    """'' when finished, else why the job is skipped."""
    status = job_status(root, job)
    if status == "done":
        return ""
    return "not started" if status == "new" else "not finished (no done marker)"


def run_robustness(
    spec: ExperimentSpec,
    scale: str,
    root: Path,
    episodes: int = 16,
    seed: int = 12_345,
    progress: Callable[[JobProgress, int, int], None] | None = None,
) -> tuple[list[Group], list[tuple[str, str]]]:
    """Evaluate every finished transfer job under every condition; (groups, [(skipped job, why)])."""
    if episodes < 1:
        raise RunError(f"--episodes must be >= 1, got {episodes}")
    groups_by = transfer_groups(plan(spec, scale, root), spec.methods)
    joints = {name: _joints(spec.robot_path(spec.target(name).robot)) for name in {r for _, r in groups_by}}
    total = sum(len(jobs) for by in groups_by.values() for jobs in by.values())
    groups, skipped, i, now = [], [], 0, code_commit()
    for (variant, robot), by in groups_by.items():
        already = spec.target(robot).broken_joints
        conds = conditions(joints[robot], seed, already)
        drawn = tuple(j for j in conds[-1].options["broken_joints"] if j not in already)
        group = Group(variant, robot, conds, drawn, len(joints[robot]), already)
        for method, jobs in by.items():
            group.planned[method] = len(jobs)
            group.results[method], group.steps[method] = {}, []
            for job in jobs:
                i += 1
                why = _status(root, job)
                if why:
                    skipped.append((job.name, why))
                    if progress is not None:
                        progress(JobProgress(job.name, 0, 0, 0.0, skipped=why), i, total)
                    continue
                start = time.perf_counter()
                results, evaluated, step = evaluate_job(root / job.name, conds, episodes, seed, now)
                group.results[method][job.seed] = results
                for result in results.values():
                    at = result.get("evaluated_at", UNRECORDED)
                    group.evaluated_at[at] = group.evaluated_at.get(at, 0) + 1
                group.steps[method].append(step)
                commit = job_commit(root, job)
                if commit is not None:
                    group.commits[commit] = group.commits.get(commit, 0) + 1
                if progress is not None:
                    wall = time.perf_counter() - start
                    progress(JobProgress(job.name, evaluated, len(conds) - evaluated, wall, step), i, total)
        groups.append(group)
    if not any(seeds for g in groups for seeds in g.results.values()):
        raise RunError(
            f"no finished transfer runs under {root} ({len(skipped)} planned, none done); "
            "run `memo experiment run` first"
        )
    return groups, skipped


# -- the table -----------------------------------------------------------------------------------
def _values(group: Group, method: str, cond: str, key: str) -> list[float]:
    return [float(r[cond][key]) for r in group.results[method].values() if key in r[cond]]


def _cell(group: Group, method: str, cond: Condition, clean: str) -> str:
    v = _values(group, method, cond.name, "eval_return")
    if not v:
        return "-"
    text = f"{np.mean(v):.2f} +- {np.std(v):.2f}"
    rate = _values(group, method, cond.name, "success_rate")
    if rate:
        text += f", success {100 * np.mean(rate):.0f}% +- {100 * np.std(rate):.0f}%"
    if cond.name != clean:
        base = float(np.mean(_values(group, method, clean, "eval_return")))
        text += f" ({100 * np.mean(v) / base:.0f}%)" if base > 0 else " (n/a: clean <= 0)"
    return text


def _steps(steps: list[int]) -> str:
    uniq = sorted(set(steps))
    return ", ".join(f"{s:,}" for s in uniq) if uniq else "-"


def group_markdown(group: Group, title: str, episodes: int, seed: int, commits: bool = True) -> str:
    """One pair's table; `commits`: end with its runs' commit line (when the experiment has several pairs)."""
    clean = group.conditions[0].name
    lines = [
        f"### {title}",
        "",
        f"Broken joints ({len(group.broken)} of {group.n_joints} actuated joints, drawn with seed {seed}): "
        + ", ".join(f"`{j}`" for j in group.broken)
        + (
            f", on top of the {len(group.already)} broken on the target as trained: "
            + ", ".join(f"`{j}`" for j in group.already)
            if group.already
            else ""
        )
        + ".",
        "",
        "| method | seeds evaluated | checkpoint step | "
        + " | ".join(c.name for c in group.conditions)
        + " |",
        "| --- | --- | --- | " + " | ".join("---" for _ in group.conditions) + " |",
    ]
    for method, seeds in group.results.items():
        done, planned = len(seeds), group.planned[method]
        mark = f"{done}/{planned}" + (" (incomplete)" if done < planned else "")
        cells = [_cell(group, method, c, clean) for c in group.conditions]
        lines.append(f"| {method} | {mark} | {_steps(group.steps[method])} | " + " | ".join(cells) + " |")
    lines += [
        "",
        f"Cells: eval return (the return without the action penalty) over {episodes} deterministic "
        "episodes per seed, then mean +- std over the seeds evaluated; in parentheses, the condition's "
        "mean as a share of the same method's clean mean.",
        "",
    ]
    if commits:
        lines += [commit_line(group.commits), ""]
    return "\n".join(lines)


def markdown(
    spec: ExperimentSpec,
    scale: str,
    groups: list[Group],
    skipped: list[tuple[str, str]],
    command: str,
    episodes: int,
    seed: int,
) -> str:
    commits = sum((Counter(g.commits) for g in groups), Counter())
    evaluated_at = sum((Counter(g.evaluated_at) for g in groups), Counter())
    lines = [
        f"# Robustness: {spec.name} ({scale} scale)",
        "",
        f"Made by `{command}`.",
        "",
        f"Each finished transfer run's final policy (checkpoints/{CHECKPOINT}.pt: what the run ended "
        "with after its budget, the policy a user deploys), evaluated with no further training, "
        f"deterministically, over {episodes} episodes of envs seeded {seed} (the same for every "
        f"method and seed), under each condition (docs/ROBUSTNESS.md):",
        "",
    ]
    lines += [f"- **{c.name}**: {c.description}." for c in groups[0].conditions]
    lines += ["", commit_line(commits), "", evaluation_line(evaluated_at), ""]
    if skipped:
        lines += [
            f"**Skipped: {len(skipped)} transfer job(s) not finished** (their rows count fewer seeds; "
            "rerun `memo experiment run`, then this command, to add them):",
            "",
            *[f"- {name}: {why}" for name, why in skipped],
            "",
        ]
    for g in groups:
        move = target_title(spec, g.robot)
        title = f"{g.variant}: {move}" if g.variant else move
        lines.append(group_markdown(g, title, episodes, seed, commits=len(groups) > 1))
    return "\n".join(lines).rstrip("\n") + "\n"


def evaluation_line(evaluated_at: dict[str, int]) -> str:
    """'Evaluated at commit ...': the commits whose code measured the table's results (a result
    read from a run's cache keeps the commit it was evaluated at)."""
    parts = [
        (f"`{c}`" if c != UNRECORDED else "a commit not recorded") + f" ({n} result{'s' * (n != 1)})"
        for c, n in sorted(evaluated_at.items(), key=lambda kv: -kv[1])
    ]
    if list(evaluated_at) == [UNRECORDED]:
        return "Evaluation commit not recorded (results cached before it was kept, or evaluated outside git)."
    if len(parts) == 1:
        return f"Evaluated at commit {parts[0]}."
    return f"Evaluated at commits {', '.join(parts)}; a cached result keeps the commit that evaluated it."


def write_csv(path: Path, groups: list[Group]) -> None:
    """One row per (group, method, seed, condition)."""
    cols = ["variant", "robot", "method", "seed", "condition", "options", "checkpoint", "step"]
    cols += ["episodes", "eval_seed", "eval_return", "return", "return_std", "success_rate", "share_of_clean"]
    rows = []
    for g in groups:
        clean = g.conditions[0].name
        for method, seeds in g.results.items():
            for s, by in seeds.items():
                base = float(by[clean]["eval_return"])
                for c in g.conditions:
                    r = by[c.name]
                    share = float(r["eval_return"]) / base if base > 0 else ""
                    rows.append(
                        [g.variant, g.robot, method, s, c.name, json.dumps(c.options, sort_keys=True)]
                        + [r.get("checkpoint", ""), r["step"], r["episodes"], r["eval_seed"]]
                        + [f"{r['eval_return']:.4f}", f"{r['return']:.4f}", f"{r['return_std']:.4f}"]
                        + [r.get("success_rate", ""), share if share == "" else f"{share:.4f}"]
                    )
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(cols)
    w.writerows(rows)
    atomic_write_text(path, buf.getvalue())


def write_robustness(
    spec: ExperimentSpec,
    scale: str,
    root: Path,
    command: str,
    episodes: int = 16,
    seed: int = 12_345,
    progress=None,
    out: Path | None = None,
) -> tuple[Path, list[tuple[str, str]]]:
    """Evaluate (what is not cached), write ROBUSTNESS.md and robustness.csv to `out` (default
    `root`); return the Markdown's path and the skipped jobs."""
    groups, skipped = run_robustness(spec, scale, root, episodes, seed, progress)
    text = markdown(spec, scale, groups, skipped, command, episodes, seed)
    out = root if out is None else Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / MARKDOWN
    atomic_write_text(path, text)
    write_csv(out / CSV_NAME, groups)
    return path, skipped
