"""Read an experiment's transfer runs and write its report (Markdown table, PNG, CSV).

Transfer jobs come from the experiment's plan and are grouped by (variant, robot, method): one
comparison table and curve set per (variant, robot), each with its own best baseline and ratio,
and, when the spec has variants, an overview table (rows: variant; columns: each method's final
return). A method whose seeds are not all finished (no done marker) or missing is marked in its
table and named in a warning at the top; the commit(s) the runs were made at (from the done
markers) head the report and each table.
"""

from __future__ import annotations

import csv
import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from memo.errors import RunError
from memo.experiments import report
from memo.experiments.plan import Job, plan
from memo.experiments.runner import DONE_MARKER, SUMMARY
from memo.experiments.spec import ExperimentSpec

UNKNOWN_COMMIT = "unknown"
FINALS_SUFFIX = ".finals.csv"  # beside each <stem>.csv: memo.experiments.published reads both
FINALS_COLUMNS = [
    "method", "seeds", "seeds_done", "seeds_planned", "final", "final_std", "seed_finals", "seed_ends",
]  # fmt: skip


def _numbers(values, digits: int = 4) -> str:
    return " ".join(f"{v:.{digits}f}" for v in values)


def write_finals_csv(path: Path, group: Group) -> None:
    """`group`'s rows (as its report table prints them) and each seed's final, one line a method."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(FINALS_COLUMNS)
        for r in group.rows:
            c = group.curves[r.method]
            done = "" if r.seeds_done is None else r.seeds_done
            planned = "" if r.seeds_planned is None else r.seeds_planned
            w.writerow(
                [r.method, r.seeds, done, planned, f"{r.final:.4f}", f"{r.final_std:.4f}"]
                + [_numbers(c.finals), _numbers(c.ends, 0)]
            )


def method_curves(root: Path, robot: str, methods, seeds) -> dict[str, report.Curve]:
    """Mean +- std curve per method from `root/transfer/<robot>/<method>/seed*/metrics.csv`."""
    curves = {}
    for method in methods:
        runs = []
        for seed in seeds:
            path = root / "transfer" / robot / method / f"seed{seed}" / "metrics.csv"
            if path.is_file():
                steps, values = report.read_curve(path)
                if len(steps):
                    runs.append((steps, values))
        if runs:
            curves[method] = report.mean_curve(runs)
    return curves


def transfer_groups(jobs: list[Job], methods=()) -> dict[tuple[str, str], dict[str, list[Job]]]:
    """Transfer jobs (those with a robot and a seed) by (variant, robot), then method (in
    `methods` order where given, else plan order), then seed in plan order."""
    order = {m: i for i, m in enumerate(methods)}
    groups: dict[tuple[str, str], dict[str, list[Job]]] = {}
    for job in jobs:
        if job.robot and job.seed is not None:
            groups.setdefault((job.variant, job.robot), {}).setdefault(job.method, []).append(job)
    return {
        key: dict(sorted(by.items(), key=lambda kv: order.get(kv[0], len(order))))
        for key, by in groups.items()
    }


def job_commit(root: Path, job: Job) -> str | None:
    """The commit in a finished job's done marker; UNKNOWN_COMMIT when the marker has none (older
    markers, or code outside a git checkout); None when the job is not finished."""
    marker = root / job.name / DONE_MARKER
    if not marker.is_file():
        return None
    try:
        commit = json.loads(marker.read_text()).get("commit")
    except (json.JSONDecodeError, AttributeError):
        commit = None
    return commit or UNKNOWN_COMMIT


@dataclass(frozen=True)
class MethodRuns:
    """One method's seeds in one (variant, robot) group."""

    method: str
    curve: report.Curve | None  # None when no seed logged a rollout yet
    planned: int
    done: int
    logged: int  # seeds with at least one logged rollout (those in the curve)
    commits: dict[str, int] = field(default_factory=dict)  # commit -> finished jobs

    @property
    def complete(self) -> bool:
        return self.done == self.planned


def read_method(root: Path, method: str, jobs: list[Job]) -> MethodRuns:
    runs, done, commits = [], 0, {}
    for job in jobs:
        path = root / job.name / "metrics.csv"
        if path.is_file():
            steps, values = report.read_curve(path)
            if len(steps):
                runs.append((steps, values))
        commit = job_commit(root, job)
        if commit is not None:
            done += 1
            commits[commit] = commits.get(commit, 0) + 1
    curve = report.mean_curve(runs) if runs else None
    return MethodRuns(method, curve, len(jobs), done, len(runs), commits)


def success_table(root: Path, jobs_by: dict[str, list[Job]]) -> list[str]:
    """Grasp tasks: each method's success rate (the share of training episodes whose last step
    lifted the object), the mean of its last FINAL_WINDOW rollouts per seed, then mean +- std
    over seeds. Empty when no run logs a success rate (locomotion)."""
    rates: dict[str, list[float]] = {}
    for method, jobs in jobs_by.items():
        for job in jobs:
            path = root / job.name / "metrics.csv"
            if path.is_file():
                _, values = report.read_curve(path, "success_rate")
                if len(values):
                    rates.setdefault(method, []).append(report.run_final(values))
    if not rates:
        return []
    lines = [
        f"Success rate (episodes that lift the object; mean of the last {report.FINAL_WINDOW} rollouts "
        "per seed, mean +- std over seeds):",
        "",
        "| method | success rate | seeds |",
        "| --- | --- | --- |",
    ]
    lines += [
        f"| {m} | {100 * np.mean(v):.0f}% +- {100 * np.std(v):.0f}% | {len(v)} |" for m, v in rates.items()
    ]
    return ["\n".join(lines)]


def zero_shot_table(root: Path, jobs_by: dict[str, list[Job]]) -> list[str]:
    """Each transferring method's return before any training on the target (zero_shot.json,
    written by `memo transfer`), mean +- std over seeds. Empty when no run has one."""
    from memo.transfer import ZERO_SHOT

    found: dict[str, list[dict]] = {}
    replaced: list[str] = []
    for method, jobs in jobs_by.items():
        for job in jobs:
            path = root / job.name / ZERO_SHOT
            if path.is_file():
                found.setdefault(method, []).append(json.loads(path.read_text()))
                if "replaced" in found[method][-1]:
                    replaced.append(job.name)
    if not found:
        return []
    grasp = any("success_rate" in r for rs in found.values() for r in rs)
    whole = any("--load-master" in job.args for jobs in jobs_by.values() for job in jobs)
    lines = [
        "Zero-shot: the transferred policy as loaded, before any training on the target (deterministic, "
        f"{next(iter(found.values()))[0]['episodes']} episodes per seed; return without the action "
        "penalty, mean +- std over seeds). "
        + (
            "Here every method's whole pretrained policy (MeMo's and RL (Modular)'s master loaded too)."
            if whole
            else "MeMo's and RL (Modular)'s master is new and untrained here; the graph baselines' "
            "whole policy is the pretrained one."
        ),
        "",
        "| method | zero-shot return |" + (" success |" if grasp else "") + " seeds |",
        "| --- | --- |" + (" --- |" if grasp else "") + " --- |",
    ]
    for method, results in found.items():
        ev = [r["eval_return"] for r in results]
        row = f"| {method} | {np.mean(ev):.2f} +- {np.std(ev):.2f} |"
        if grasp:
            row += f" {100 * np.mean([r.get('success_rate', 0.0) for r in results]):.0f}% |"
        lines.append(row + f" {len(results)} |")
    if replaced:  # memo.transfer.record_zero_shot: the code changed between a run's start and a resume
        lines += ["", f"Re-evaluated on a resume (the code changed since the run began; the old value under "
                  f"`replaced` in its zero_shot.json): {', '.join(f'`{n}`' for n in replaced)}."]  # fmt: skip
    return ["\n".join(lines)]


def commit_line(commits: dict[str, int]) -> str:
    """'runs made at commit(s): ...' of the finished transfer runs a table is made of, flagged
    when they ran different commits."""
    if not commits:
        return "Runs made at commit(s): none recorded (no finished job yet)."
    parts = [
        f"`{c}` ({n} transfer run{'s' * (n != 1)})" for c, n in sorted(commits.items(), key=lambda kv: -kv[1])
    ]
    if len(commits) == 1:
        return f"Runs made at commit(s): {parts[0]}."
    return f"**Runs made at different commits** (compare with care): {', '.join(parts)}."


def _merge(into: dict[str, int], more: dict[str, int]) -> None:
    for c, n in more.items():
        into[c] = into.get(c, 0) + n


def _steps(x: float) -> str:
    return f"{x:,.0f}"


def _notes(by: dict[str, MethodRuns]) -> list[str]:
    """What a reader must know before comparing the rows: unfinished seeds, uneven ends."""
    notes = []
    for m in by.values():
        if not m.complete:
            notes.append(
                f"**{m.method}: {m.done}/{m.planned} seeds finished** ({m.logged} with a logged rollout): "
                "its row is not final."
            )
        if m.curve is not None and len(set(m.curve.ends)) > 1:
            notes.append(
                f"{m.method}: seeds end at different steps ({', '.join(map(_steps, m.curve.ends))}); its "
                f"mean curve and crossings use the common range up to {_steps(m.curve.steps[-1])}, its "
                f"final return each seed's own last {report.FINAL_WINDOW} rollouts."
            )
    ends = {m.method: float(m.curve.steps[-1]) for m in by.values() if m.curve is not None}
    if len(set(ends.values())) > 1:
        notes.append(
            "Methods end at different steps ("
            + ", ".join(f"{k} {_steps(v)}" for k, v in ends.items())
            + "): final returns are not at equal budgets."
        )
    return notes


def target_title(spec: ExperimentSpec, name: str) -> str:
    """'centipede-6 -> centipede-12' (structure), 'centipede-6: locomotion-frozen -> locomotion-gap'
    (task), with the broken joints counted."""
    train = Path(spec.train_robot).stem
    target = spec.target(name)
    if target is None:
        return f"{train} -> {name}"
    if target.kind == "task":
        return f"{train}: {Path(spec.task).stem} -> {Path(target.task).stem}"
    broken = f" ({len(target.broken_joints)} joints broken)" if target.broken_joints else ""
    return f"{train} -> {Path(target.robot).stem}{broken}"


def _target_line(spec: ExperimentSpec, name: str) -> str:
    target = spec.target(name)
    line = f"Task `{Path(spec.task).stem}`, {target_title(spec, name)}"
    if target is not None and target.kind == "task":
        line = f"Task transfer, {target_title(spec, name)}"
    if target is not None and target.broken_joints:
        line += f"; broken joints: {', '.join(f'`{j}`' for j in target.broken_joints)}"
    return line


def stem(variant: str, robot: str) -> str:
    """The file name (no suffix) of a (variant, target)'s curves in a report folder."""
    name = f"{variant}-{robot}" if variant else robot
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name)


@dataclass
class Group:
    """One (variant, transfer target)'s methods, read: its curves and comparison rows."""

    variant: str
    robot: str  # the target's name
    jobs_by: dict[str, list[Job]]
    by: dict[str, MethodRuns]
    curves: dict[str, report.Curve]
    rows: list[report.Row] = field(default_factory=list)  # empty when no run logged a rollout
    best: str | None = None
    ratio: report.Ratio | None = None


def read_groups(spec: ExperimentSpec, scale: str, root: Path) -> list[Group]:
    """Every (variant, target) of the plan with its runs read from `root`, in plan order."""
    groups = []
    for (variant, robot), jobs_by in transfer_groups(plan(spec, scale, root), spec.methods).items():
        by = {method: read_method(root, method, jobs) for method, jobs in jobs_by.items()}
        curves = {m.method: m.curve for m in by.values() if m.curve is not None}
        group = Group(variant, robot, jobs_by, by, curves)
        if curves:
            rows, group.best, group.ratio = report.comparison(curves)
            group.rows = [
                report.Row(
                    r.method,
                    r.final,
                    r.final_std,
                    r.steps_to_best_baseline,
                    r.seeds,
                    by[r.method].done,
                    by[r.method].planned,
                    r.end,
                )
                for r in rows
            ]
        groups.append(group)
    return groups


def write_report(spec: ExperimentSpec, scale: str, root: Path, command: str, out: Path | None = None) -> Path:
    """Write `out/REPORT.md` (default `root/report`) + one PNG and CSV per (variant, transfer
    robot); return its path."""
    out = root / "report" if out is None else Path(out)
    out.mkdir(parents=True, exist_ok=True)
    b = spec.budget(scale)
    summary_path = root / SUMMARY
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
    groups = read_groups(spec, scale, root)
    with_variants = any(g.variant for g in groups)
    robots = {g.robot for g in groups}
    sections, overview, warnings, commits = [], [], [], {}
    for g in groups:
        variant, robot, jobs_by, by, curves = g.variant, g.robot, g.jobs_by, g.by, g.curves
        rows, best, ratio = g.rows, g.best, g.ratio
        for m in by.values():
            _merge(commits, m.commits)
        where = " / ".join(x for x in (variant, robot) if x)
        warnings += [
            f"- {where} / {m.method}: {m.done}/{m.planned} seeds finished"
            + (f", {m.planned - m.logged} with no logged rollout" if m.logged < m.planned else "")
            for m in by.values()
            if not m.complete
        ]
        move = target_title(spec, robot)
        title = f"{variant}: {move}" if variant else move
        if not curves:
            sections += [f"### {title}", "", "No transfer run has logged a rollout yet.", ""]
            continue
        group_commits: dict[str, int] = {}
        for m in by.values():
            _merge(group_commits, m.commits)
        first = next(iter(jobs_by.values()))[0]
        transfer_steps = first.arg("--steps") or f"{b.transfer_steps}"
        seeds = sorted({j.seed for jobs in jobs_by.values() for j in jobs})
        budget = (
            (f"Variant `{variant}`. " if variant else "") + f"{_target_line(spec, robot)}. Budget: expert "
            f"{b.expert_steps:,} steps, {b.imitation_iterations} DAgger iterations, transfer "
            f"{int(transfer_steps):,} steps per run; seeds {seeds}."
        )
        notes = _notes(by) + success_table(root, jobs_by) + zero_shot_table(root, jobs_by)
        if len(groups) > 1:  # with one target the head's line says it
            notes.append(commit_line(group_commits))
        against, ablations = report.ratios_by_baseline(curves), report.ratios_by_ablation(curves)
        sections.append(report.markdown_table(title, rows, best, ratio, budget, notes, against, ablations))
        name = stem(variant, robot)
        report.plot_curves(out / f"{name}.png", f"{spec.name}: {where or robot}", curves)
        report.write_curves_csv(out / f"{name}.csv", curves)
        write_finals_csv(out / f"{name}{FINALS_SUFFIX}", g)
        sections += [f"![curves]({name}.png)", ""]
        overview.append((variant, robot, rows, ratio))
    if not overview:
        raise RunError(
            f"no transfer runs have logged a rollout under {root}; run `memo experiment run` first"
        )
    head = [f"# {spec.name} ({scale} scale)", "", f"Made by `{command}`.", ""]
    if warnings:
        head += [
            "**Warning: this experiment is incomplete.** Not every seed has finished, so some methods "
            "are compared at fewer steps or seeds than planned (column 'seeds done'); rerun "
            "`memo experiment run` to finish them:",
            "",
            *warnings,
            "",
        ]
    head += [commit_line(commits), ""]
    if with_variants:
        head += _overview(spec.methods, overview, len(robots) > 1)
    sections = head + sections
    if summary:
        sections += [
            f"Wall time {summary['wall_s']:.0f} s for the {summary['ran']} jobs run in the last "
            f"invocation; its {_cores(summary.get('cpus'))} busy "
            f"{100 * (summary['core_busy_share'] or 0):.0f}% of it.",
            "",
        ]
    path = out / "REPORT.md"
    path.write_text("\n".join(sections))
    return path


def _cores(cpus) -> str:
    """'2 cores', '1 core': what the run was given (a summary before 2026-12-15 has no count)."""
    return "cores" if not cpus else f"{cpus} core{'s' * (cpus != 1)}"


def _overview(methods, overview, per_robot: bool) -> list[str]:
    """Rows: variant (and robot, with several); columns: each method's final return, the ratios."""
    present = [m for m in methods if any(r.method == m for _, _, rows, _ in overview for r in rows)]
    cols = ["variant", *(["robot"] if per_robot else []), *present, "best baseline"]
    cols += [f"ratio ({report.PAPER_RATIO})", report.CROSSING_RATIO]
    lines = [
        "## Overview by variant",
        "",
        f"Final return per method (mean of the last {report.FINAL_WINDOW} rollouts per seed, mean +- std "
        "over seeds; * = not all seeds finished). Each variant has its own best baseline and ratio.",
        "",
        "| " + " | ".join(cols) + " |",
        "| " + " | ".join("---" for _ in cols) + " |",
    ]
    for variant, robot, rows, ratio in overview:
        by = {r.method: r for r in rows}

        def cell(m, by=by):
            r = by.get(m)
            if r is None:
                return "-"
            star = "*" if r.seeds_planned is not None and (r.seeds_done or 0) < r.seeds_planned else ""
            return f"{r.final:.2f} +- {r.final_std:.2f}{star}"

        cells = [variant or "(none)", *([robot] if per_robot else []), *map(cell, present)]
        cells += [ratio.baseline or "none", report.format_ratio(ratio), report.format_crossing_ratio(ratio)]
        lines.append("| " + " | ".join(cells) + " |")
    return [*lines, ""]
