"""`memo experiment report A.yaml B.yaml ...`: one table of every pair x method across specs, and
a figure grid of their curves (OVERVIEW.md, overview.png, overview.csv).

Each spec's runs are read from `<runs>/<spec name>/<scale>` (the default layout of `memo
experiment run`, and of experiments/run_faithful.sh's MEMO_RUNS). A row is one (spec, variant,
transfer target); its ratio is that row's own (against its own best baseline), as in the
per-spec reports, which are written alongside.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

from memo.errors import RunError
from memo.experiments import report
from memo.experiments.published import read_published_groups
from memo.experiments.reporting import Group, read_groups, target_title
from memo.experiments.spec import ExperimentSpec


@dataclass(frozen=True)
class Pair:
    spec: ExperimentSpec
    group: Group
    published: Path | None = None  # the report folder it was read from, when not from its runs

    @property
    def title(self) -> str:
        move = target_title(self.spec, self.group.robot)
        return f"{self.group.variant}: {move}" if self.group.variant else move


def read_pairs(
    specs: list[ExperimentSpec], scale: str, runs: Path, published: list[Path] = ()
) -> tuple[list[Pair], list[str]]:
    """Every (spec, variant, target) with a logged rollout, and the specs that have none yet. A
    spec with nothing under `runs` is read from the first of the `published` folders that holds
    its report's files (`<folder>/<spec name>/`, memo.experiments.published)."""
    pairs, missing = [], []
    for spec in specs:
        root = runs / spec.name / scale
        found = [Pair(spec, g) for g in read_groups(spec, scale, root) if g.curves] if root.is_dir() else []
        for folder in published:
            if found:
                break
            found = [
                Pair(spec, g, folder / spec.name)
                for g in read_published_groups(spec, scale, folder / spec.name)
            ]
        if not found:
            reports = "".join(f"; no report in {p / spec.name}" for p in published)
            missing.append(f"{spec.name} (nothing logged under {root}{reports})")
        pairs += found
    return pairs, missing


PUBLISHED_MARK = " (report)"
NOT_YET = "to come"  # a method of the spec with nothing logged yet ("-": not a method of the spec)


def _methods(specs: list[ExperimentSpec]) -> list[str]:
    out: list[str] = []
    for spec in specs:
        out += [m for m in spec.methods if m not in out]
    return out


def _cell(row: report.Row | None) -> str:
    if row is None:
        return NOT_YET
    star = "*" if row.seeds_planned is not None and (row.seeds_done or 0) < row.seeds_planned else ""
    return f"{row.final:.1f} +- {row.final_std:.1f}{star}"


def _ratio_cell(g: Group) -> str:
    """The row's ratio; when MeMo never reaches the best baseline, also its ratio to the best
    baseline it does reach (`report.ratios_by_baseline`), as the per-spec report lists them all."""
    if g.ratio is None:
        return "-"
    text = report.format_ratio(g.ratio)
    if g.ratio.value is None:
        reached = [(m, r) for m, r in report.ratios_by_baseline(g.curves).items() if r.value is not None]
        if reached:
            m, r = reached[0]
            text += f"; {report.format_short_ratio(r)} vs {m}, the best baseline MeMo reaches"
    return text


def overview_lines(pairs: list[Pair], methods: list[str], missing: list[str], command: str) -> list[str]:
    cols = ["experiment", "transfer", *methods, "best baseline", f"MeMo ratio ({report.PAPER_RATIO})"]
    lines = [
        "# Overview: every pair and method",
        "",
        f"Made by `{command}`.",
        "",
        f"Final return per method on the target (mean of the last {report.FINAL_WINDOW} rollouts per "
        "seed, return without the action penalty, mean +- std over seeds; * = not all seeds finished; "
        f"- = not in that spec; {NOT_YET} = in it, nothing logged yet). Ratio: the best baseline's whole budget over the steps MeMo's smoothed "
        "curve needs to first reach the baseline's final return (the paper's), each row against its "
        "own best baseline (and, where MeMo never reaches it, against the best baseline it does). Per-spec reports, with the commits the runs were made at: "
        "`<runs>/<experiment>/<scale>/report/REPORT.md`.",
        "",
        "| " + " | ".join(cols) + " |",
        "| " + " | ".join("---" for _ in cols) + " |",
    ]
    for pair in pairs:
        g = pair.group
        by = {r.method: r for r in g.rows}
        ratio = _ratio_cell(g)
        name = pair.spec.name + (PUBLISHED_MARK if pair.published else "")
        cells = [name, pair.title]
        cells += [_cell(by.get(m)) if m in pair.spec.methods else "-" for m in methods]
        cells += [g.best or "none", ratio]
        lines.append("| " + " | ".join(cells) + " |")
    folders = sorted({str(p.published) for p in pairs if p.published})
    if folders:
        lines += [
            "",
            f"{PUBLISHED_MARK} Read from its published report (its curves and finals CSVs; no runs under "
            f"the --runs folder): {', '.join(f'`{f}`' for f in folders)}. Its REPORT.md there names the "
            "commits its runs were made at.",
        ]
    if missing:
        lines += ["", "No runs yet: " + "; ".join(missing) + "."]
    return [*lines, "", "![curves](overview.png)", ""]


def write_grid(path: Path, pairs: list[Pair], methods: list[str], columns: int = 3) -> None:
    plt = report.pyplot()
    palette = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    colors = {m: palette[i % len(palette)] for i, m in enumerate(methods)}
    rows = math.ceil(len(pairs) / columns)
    fig, axes = plt.subplots(rows, columns, figsize=(5 * columns, 3.6 * rows), dpi=100, squeeze=False)
    for ax, pair in zip(axes.flat, pairs, strict=False):
        report.draw_curves(ax, f"{pair.spec.name}\n{pair.title}", pair.group.curves, 7, colors)
    for ax in list(axes.flat)[len(pairs) :]:
        ax.axis("off")
    # two short lines: one long line was taller than a one-row grid and was cut at both ends
    fig.supylabel(f"return, no action penalty\n(dashed: {report.FINAL_WINDOW}-rollout average)")
    fig.tight_layout()
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)


def write_csv(path: Path, pairs: list[Pair], methods: list[str]) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["experiment", "variant", "target", "method", "final", "final_std", "seeds", "ratio"])
        for pair in pairs:
            g = pair.group
            ratio = g.ratio.value if g.ratio is not None else None
            for r in g.rows:
                if r.method in methods:
                    w.writerow(
                        [pair.spec.name, g.variant, g.robot, r.method, f"{r.final:.4f}", f"{r.final_std:.4f}"]
                        + [r.seeds, "" if ratio is None or r.method != "memo" else f"{ratio:.4f}"]
                    )


def write_overview(
    specs: list[ExperimentSpec], scale: str, runs: Path, out: Path, command: str, published: list[Path] = ()
) -> Path:
    """Write out/OVERVIEW.md, overview.png and overview.csv across `specs` (a spec without runs
    read from `published` report folders, see read_pairs); return the .md path."""
    pairs, missing = read_pairs(specs, scale, runs, published)
    if not pairs:
        raise RunError(f"no experiment under {runs} has logged a transfer rollout at scale {scale!r}")
    methods = _methods(specs)
    out.mkdir(parents=True, exist_ok=True)
    write_grid(out / "overview.png", pairs, methods)
    write_csv(out / "overview.csv", pairs, methods)
    path = out / "OVERVIEW.md"
    path.write_text("\n".join(overview_lines(pairs, methods, missing, command)))
    return path
