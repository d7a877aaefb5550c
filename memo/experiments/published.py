"""A report folder as data: what `reporting.write_report` publishes beside REPORT.md is enough to
rebuild each (variant, target)'s comparison without the runs.

    <stem>.csv          the mean curves (method, steps, mean, std, seeds, smoothed)
    <stem>.finals.csv   per method: seeds in the curve, seeds done / planned, the final return
                        and its std over seeds as the report prints them, each seed's final
                        return and last step (space-separated; empty where not recorded)

`read_published_groups` turns a folder back into `reporting.Group`s: the curves rebuilt from the
CSVs (the figure; the ratio, re-read on the smoothed curve as the report reads it) and the rows'
finals taken from the finals file. `memo experiment report A.yaml B.yaml --published DIR` uses
it for a spec whose runs are not under --runs (they were moved, shared as a report, or lost),
so an overview can still span every pair.
"""

from __future__ import annotations

import csv
from collections import defaultdict
from pathlib import Path

import numpy as np

from memo.errors import RunError
from memo.experiments import report
from memo.experiments.plan import plan
from memo.experiments.reporting import FINALS_COLUMNS, FINALS_SUFFIX, Group, stem, transfer_groups
from memo.experiments.spec import ExperimentSpec


def _optional_int(text: str) -> int | None:
    return int(text) if text.strip() else None


def _curves(curves_csv: Path, finals: dict[str, dict]) -> dict[str, report.Curve]:
    columns: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    with open(curves_csv, newline="") as f:
        for row in csv.DictReader(f):
            for key in ("steps", "mean", "std", "smoothed"):
                columns[row["method"]][key].append(float(row[key]))
    curves = {}
    for method, fin in finals.items():
        col = columns.get(method)
        if not col:
            raise RunError(
                f"{curves_csv}: no curve of {method!r}, which {curves_csv.stem}{FINALS_SUFFIX} lists"
            )
        curves[method] = report.Curve(
            steps=np.asarray(col["steps"]),
            mean=np.asarray(col["mean"]),
            std=np.asarray(col["std"]),
            seeds=int(fin["seeds"]),
            smooth=np.asarray(col["smoothed"]),
            finals=tuple(float(x) for x in fin["seed_finals"].split()),
            ends=tuple(float(x) for x in fin["seed_ends"].split()),
        )
    return curves


def read_finals(path: Path) -> dict[str, dict]:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or set(FINALS_COLUMNS) - set(rows[0]):
        raise RunError(
            f"{path}: expected the columns {', '.join(FINALS_COLUMNS)}; write the folder again with "
            "`memo experiment report SPEC` from the runs, or remove the file to leave the pair out"
        )
    return {r["method"]: r for r in rows}


def read_published_groups(spec: ExperimentSpec, scale: str, folder: Path) -> list[Group]:
    """The spec's (variant, target) groups whose two files are in `folder`, in plan order."""
    groups = []
    # the plan only names the targets here; a root in the default layout satisfies pretraining_from
    for variant, robot in transfer_groups(plan(spec, scale, Path(spec.name) / scale), spec.methods):
        curves_csv = folder / f"{stem(variant, robot)}.csv"
        finals_csv = folder / f"{stem(variant, robot)}{FINALS_SUFFIX}"
        if not (curves_csv.is_file() and finals_csv.is_file()):
            continue
        finals = read_finals(finals_csv)
        curves = _curves(curves_csv, finals)
        rows, best, ratio = report.comparison(curves)
        fixed = [
            report.Row(
                r.method,
                float(finals[r.method]["final"]),
                float(finals[r.method]["final_std"]),
                r.steps_to_best_baseline,
                r.seeds,
                _optional_int(finals[r.method]["seeds_done"]),
                _optional_int(finals[r.method]["seeds_planned"]),
                r.end,
            )
            for r in rows
        ]
        groups.append(Group(variant, robot, {}, {}, curves, fixed, best, ratio))
    return groups
