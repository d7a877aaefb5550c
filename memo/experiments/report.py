"""Learning curves -> mean +- std per method, the comparison table, Markdown, PNG and CSV.

A curve is (steps [K], returns [K]) from one run's metrics.csv. All seeds of a method are
interpolated onto one step grid before averaging, so runs logged at different steps compare.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from memo.experiments.spec import BASELINES

FINAL_WINDOW = 3  # final return = mean of the last FINAL_WINDOW points of the mean curve


@dataclass(frozen=True)
class Curve:
    steps: np.ndarray  # [K] environment steps
    mean: np.ndarray  # [K]
    std: np.ndarray  # [K]
    seeds: int


def read_curve(metrics_csv: Path, column: str = "eval_return") -> tuple[np.ndarray, np.ndarray]:
    """(steps [K], values [K]) of one run, rows in order, rows without `column` skipped."""
    steps, values = [], []
    with open(metrics_csv, newline="") as f:
        for row in csv.DictReader(f):
            if row.get(column) not in (None, "", "nan"):
                steps.append(float(row["steps"]))
                values.append(float(row[column]))
    return np.asarray(steps), np.asarray(values)


def mean_curve(runs: list[tuple[np.ndarray, np.ndarray]], points: int = 50) -> Curve:
    """Average seeds on a shared grid from 0 to the shortest run's last step."""
    end = min(float(s[-1]) for s, _ in runs)
    start = max(float(s[0]) for s, _ in runs)
    grid = np.linspace(start, end, points) if end > start else np.array([end])
    values = np.stack([np.interp(grid, s, v) for s, v in runs])  # [seeds, points]
    return Curve(steps=grid, mean=values.mean(0), std=values.std(0), seeds=len(runs))


def final_return(curve: Curve) -> float:
    return float(curve.mean[-FINAL_WINDOW:].mean())


def steps_to_reach(steps: np.ndarray, values: np.ndarray, threshold: float) -> float | None:
    """First step at which the curve reaches `threshold`, or None if it never does."""
    hit = np.nonzero(values >= threshold)[0]
    return float(steps[hit[0]]) if hit.size else None


@dataclass(frozen=True)
class Row:
    method: str
    final: float
    final_std: float
    steps_to_best_baseline: float | None
    seeds: int


def comparison(curves: dict[str, Curve]) -> tuple[list[Row], str | None, float | None]:
    """Rows per method, the best baseline's name, and MeMo's sample-efficiency ratio to it.

    The ratio is the paper's: the best baseline's whole budget (the last step of its curve, where
    its final return is by definition reached) over the steps MeMo needs to reach that return.
    (The baseline's own first crossing of its final return is a poor denominator: a curve that
    starts near its end value, as a baseline that does not learn does, "reaches" it at once.)"""
    baselines = {m: c for m, c in curves.items() if m in BASELINES}
    best = max(baselines, key=lambda m: final_return(baselines[m])) if baselines else None
    target = final_return(baselines[best]) if best else None
    rows = []
    for method, c in curves.items():
        reach = steps_to_reach(c.steps, c.mean, target) if target is not None else None
        rows.append(Row(method, final_return(c), float(c.std[-FINAL_WINDOW:].mean()), reach, c.seeds))
    ratio = None
    if best and "memo" in curves:
        memo_steps = next(r.steps_to_best_baseline for r in rows if r.method == "memo")
        if memo_steps:
            ratio = float(curves[best].steps[-1]) / memo_steps
    return rows, best, ratio


def markdown_table(title: str, rows: list[Row], best: str | None, ratio: float | None, budget: str) -> str:
    def fmt(x):
        return "never" if x is None else f"{x:,.0f}"

    lines = [
        f"### {title}",
        "",
        budget,
        "",
        f"Best baseline: **{best or 'none run'}**"
        + (f" (final return {next(r.final for r in rows if r.method == best):.2f})" if best else ""),
        "",
        "| method | final return (mean +- std) | seeds | env steps to reach best baseline's final |",
        "| --- | --- | --- | --- |",
    ]
    lines += [
        f"| {r.method} | {r.final:.2f} +- {r.final_std:.2f} | {r.seeds} | {fmt(r.steps_to_best_baseline)} |"
        for r in rows
    ]
    if ratio:
        verdict = f" (the baseline's budget / MeMo's steps to reach its final return): **{ratio:.2f}x**"
    elif best:
        verdict = ": not defined (MeMo never reached the best baseline's final return)"
    else:
        verdict = ": not defined (no baseline in this experiment)"
    lines += ["", f"MeMo's sample-efficiency ratio to the best baseline{verdict}"]
    return "\n".join(lines) + "\n"


def write_curves_csv(path: Path, curves: dict[str, Curve]) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["method", "steps", "mean", "std", "seeds"])
        for method, c in curves.items():
            for s, m, sd in zip(c.steps, c.mean, c.std, strict=True):
                w.writerow([method, f"{s:.0f}", f"{m:.4f}", f"{sd:.4f}", c.seeds])


def plot_curves(path: Path, title: str, curves: dict[str, Curve]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    for method, c in curves.items():
        ax.plot(c.steps, c.mean, label=f"{method} (n={c.seeds})")
        ax.fill_between(c.steps, c.mean - c.std, c.mean + c.std, alpha=0.2)
    ax.set_xlabel("environment steps on the transfer robot")
    ax.set_ylabel("return (no action penalty)")
    ax.set_title(title)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
