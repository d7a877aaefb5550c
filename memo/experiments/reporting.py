"""Read an experiment's transfer runs and write its report (Markdown table, PNG, CSV)."""

from __future__ import annotations

import json
from pathlib import Path

from memo.errors import RunError
from memo.experiments import report
from memo.experiments.runner import SUMMARY
from memo.experiments.spec import ExperimentSpec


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


def write_report(spec: ExperimentSpec, scale: str, root: Path, command: str) -> Path:
    """Write `root/report/REPORT.md` (+ one PNG and CSV per transfer robot); return its path."""
    out = root / "report"
    out.mkdir(parents=True, exist_ok=True)
    b = spec.budget(scale)
    summary_path = root / SUMMARY
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
    sections = [f"# {spec.name} ({scale} scale)", "", f"Made by `{command}`.", ""]
    for robot in spec.transfer_robots:
        name = Path(robot).stem
        curves = method_curves(root, name, spec.methods, spec.seeds)
        if not curves:
            raise RunError(
                f"no finished transfer runs for {name} under {root}; run `memo experiment run` first"
            )
        rows, best, ratio = report.comparison(curves)
        budget = (
            f"Task `{spec.task}`, {Path(spec.train_robot).stem} -> {name}. Budget: expert "
            f"{b.expert_steps:,} steps, {b.imitation_iterations} DAgger iterations, transfer "
            f"{b.transfer_steps:,} steps per run; seeds {list(spec.seeds)}."
        )
        sections.append(
            report.markdown_table(f"{Path(spec.train_robot).stem} -> {name}", rows, best, ratio, budget)
        )
        report.plot_curves(out / f"{name}.png", f"{spec.name}: transfer to {name}", curves)
        report.write_curves_csv(out / f"{name}.csv", curves)
        sections += [f"![curves]({name}.png)", ""]
    if summary:
        sections += [
            f"Wall time {summary['wall_s']:.0f} s for the {summary['ran']} jobs run in the last "
            f"invocation; both cores busy {100 * (summary['core_busy_share'] or 0):.0f}% of it.",
            "",
        ]
    path = out / "REPORT.md"
    path.write_text("\n".join(sections))
    return path
