"""Learning curves -> mean +- std per method, the comparison table, Markdown, PNG and CSV.

A run's curve is (steps [K], returns [K]) from its metrics.csv: one point per logged rollout
(rows without an eval return are skipped). All seeds of a method are interpolated onto one step
grid (the union of their logged steps over the range every seed covers) before averaging, so
runs logged at different steps compare.

The numbers, defined once here and used by the experiment report and `memo demo` alike:

- final return of a method: per seed, the mean of its last FINAL_WINDOW logged rollouts; then
  mean +- std over seeds (`final_return`, `final_std`).
- steps to reach a return: the first step at which the method's *smoothed* mean curve reaches it.
  Smoothing is per seed, on the raw logged rollouts, before interpolating onto the grid: a
  trailing moving average over FINAL_WINDOW rollouts (at the start of a run, over the rollouts
  there are). The smoothed mean is then the mean over seeds of those smoothed curves. A single
  noisy rollout therefore neither sets the final return nor counts as a crossing.
- the paper's sample-efficiency ratio (`sample_efficiency`): the best baseline's whole budget
  (the last step of its curve) over the steps MeMo needs to first reach the best baseline's
  final return. The best baseline is the baseline method (BASELINES) with the highest final
  return among those whose curve runs as far as the longest (within 5%; `best_baseline`). When MeMo's first logged rollout already reaches it, the ratio is only a lower bound
  set by the log's resolution and is printed as ">= X x (a bound ...)", never as a plain number.
- a second ratio, named "first crossing vs first crossing": the best baseline's own first
  crossing of its final return (on its smoothed curve) over MeMo's first crossing of it.
- MeMo against each baseline (`ratios_by_baseline`): the paper's ratio with each comparable
  baseline's final return as the target in turn, for when the best is out of MeMo's reach and
  the next is not (never bold: the headline is the ratio to the best).
- MeMo against its ablations (`ratios_by_ablation`, spec.ABLATIONS): the same ratio with each
  ablation's final return as the target, and MeMo's final minus the ablation's.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from memo.experiments.spec import ABLATIONS, BASELINES

FINAL_WINDOW = 10  # rollouts: the final return's window and the smoothing window of crossings
_TOL = 1e-9  # relative: a smoothed curve that ends exactly at a return counts as reaching it

PAPER_RATIO = "budget vs first crossing"
CROSSING_RATIO = "first crossing vs first crossing"


@dataclass(frozen=True)
class Curve:
    """A method's mean curve. Built by `mean_curve` from raw runs; a Curve made by hand (steps,
    mean, std, seeds only) is read as one seed logging one rollout per point."""

    steps: np.ndarray  # [K] environment steps
    mean: np.ndarray  # [K]
    std: np.ndarray  # [K]
    seeds: int
    smooth: np.ndarray | None = None  # [K] mean over seeds of each seed's trailing average
    finals: tuple[float, ...] = ()  # per seed: mean of its last FINAL_WINDOW logged rollouts
    ends: tuple[float, ...] = ()  # per seed: its last logged step
    resolution: float | None = None  # env steps between logged rollouts (smallest spacing)


def read_curve(metrics_csv: Path, column: str = "eval_return") -> tuple[np.ndarray, np.ndarray]:
    """(steps [K], values [K]) of one run, rows in order, rows without `column` skipped."""
    steps, values = [], []
    with open(metrics_csv, newline="") as f:
        for row in csv.DictReader(f):
            if row.get(column) not in (None, "", "nan"):
                steps.append(float(row["steps"]))
                values.append(float(row[column]))
    return np.asarray(steps), np.asarray(values)


def trailing_mean(values: np.ndarray, window: int = FINAL_WINDOW) -> np.ndarray:
    """Trailing moving average over `window` points; the first points average what there is."""
    values = np.asarray(values, float)
    if not values.size:
        return values
    c = np.concatenate([[0.0], np.cumsum(values)])
    idx = np.arange(1, values.size + 1)
    lo = np.maximum(idx - window, 0)
    return (c[idx] - c[lo]) / (idx - lo)


def run_final(values: np.ndarray, window: int = FINAL_WINDOW) -> float:
    """One run's final return: the mean of its last `window` logged rollouts (all, if fewer)."""
    return float(np.asarray(values, float)[-window:].mean())


def _spacing(steps: np.ndarray) -> float | None:
    d = np.diff(np.asarray(steps, float))
    d = d[d > 0]
    if d.size:
        return float(d.min())
    return float(steps[0]) if len(steps) and steps[0] > 0 else None


def mean_curve(runs: list[tuple[np.ndarray, np.ndarray]], points: int | None = None) -> Curve:
    """Average seeds on a shared grid over the range every seed covers (latest first step to
    earliest last step). The grid is the union of the seeds' logged steps in that range, or
    `points` evenly spaced steps. Seeds that end at different steps are visible in `ends`."""
    end = min(float(s[-1]) for s, _ in runs)
    start = max(float(s[0]) for s, _ in runs)
    if end <= start:
        grid = np.array([end])
    elif points:
        grid = np.linspace(start, end, points)
    else:
        logged = np.unique(np.concatenate([np.asarray(s, float) for s, _ in runs]))
        grid = logged[(logged >= start) & (logged <= end)]
    values = np.stack([np.interp(grid, s, v) for s, v in runs])  # [seeds, points]
    smooth = np.stack([np.interp(grid, s, trailing_mean(v)) for s, v in runs])
    spacings = [r for r in (_spacing(s) for s, _ in runs) if r]
    return Curve(
        steps=grid,
        mean=values.mean(0),
        std=values.std(0),
        seeds=len(runs),
        smooth=smooth.mean(0),
        finals=tuple(run_final(v) for _, v in runs),
        ends=tuple(float(s[-1]) for s, _ in runs),
        resolution=min(spacings) if spacings else None,
    )


def _finals(curve: Curve) -> np.ndarray:
    return np.asarray(curve.finals if curve.finals else [run_final(curve.mean)], float)


def final_return(curve: Curve) -> float:
    """Mean over seeds of each seed's mean over its last FINAL_WINDOW logged rollouts."""
    return float(_finals(curve).mean())


def final_std(curve: Curve) -> float:
    """Std over seeds of the per-seed final returns (a hand-made Curve: its std over the window)."""
    if curve.finals:
        return float(np.std(curve.finals))
    return float(np.asarray(curve.std, float)[-FINAL_WINDOW:].mean())


def smoothed(curve: Curve) -> np.ndarray:
    """The curve crossings are read on (see the module docstring)."""
    return curve.smooth if curve.smooth is not None else trailing_mean(curve.mean)


def resolution(curve: Curve) -> float | None:
    """Env steps per logged rollout (num_envs x rollout steps), read from the curve spacing."""
    return curve.resolution if curve.resolution is not None else _spacing(curve.steps)


def steps_to_reach(steps: np.ndarray, values: np.ndarray, threshold: float) -> float | None:
    """First step at which the curve reaches `threshold`, or None if it never does."""
    tol = _TOL * max(1.0, abs(threshold))
    hit = np.nonzero(np.asarray(values) >= threshold - tol)[0]
    return float(steps[hit[0]]) if hit.size else None


def first_crossing(curve: Curve, threshold: float) -> float | None:
    """First step at which the smoothed mean curve reaches `threshold`."""
    return steps_to_reach(curve.steps, smoothed(curve), threshold)


@dataclass(frozen=True)
class Ratio:
    """MeMo's sample efficiency against the best baseline (the one definition; see the module)."""

    value: float | None  # the paper's: baseline budget / MeMo's first crossing of its final return
    bound: bool = False  # MeMo's first logged point already reaches it: value is only a lower bound
    baseline: str | None = None
    target: float | None = None  # the best baseline's final return
    budget: float | None = None  # the best baseline's last logged step
    memo_steps: float | None = None  # MeMo's first crossing of `target` (smoothed)
    baseline_steps: float | None = None  # the baseline's own first crossing of `target` (smoothed)
    resolution: float | None = None  # env steps per logged rollout of MeMo's curve
    reason: str = ""  # why `value` is None
    crossing: float | None = None  # first crossing vs first crossing: baseline_steps / memo_steps
    crossing_note: str = ""  # "lower bound", "upper bound" or why `crossing` is None


def best_baseline(curves: dict[str, Curve]) -> str | None:
    """The baseline with the highest final return among those that ran as far as any method
    (their curve's last step within 5% of the longest): a baseline interrupted after a few
    rollouts has a "final" return from its start, and neither its return nor its short budget
    is what the ratio means. All baselines compete when none ran that far."""
    pool = comparable_baselines(curves)
    return max(pool, key=lambda m: final_return(pool[m])) if pool else None


def comparable_baselines(curves: dict[str, Curve]) -> dict[str, Curve]:
    """The baselines that compete for best (see `best_baseline`): those that ran as far as any
    method, or every baseline when none did."""
    baselines = {m: c for m, c in curves.items() if m in BASELINES}
    if not baselines:
        return {}
    longest = max(float(c.steps[-1]) for c in curves.values())
    complete = {m: c for m, c in baselines.items() if float(c.steps[-1]) >= 0.95 * longest}
    return complete or baselines


def ratios_by_baseline(curves: dict[str, Curve], memo: str = "memo") -> dict[str, Ratio]:
    """MeMo's ratio against each comparable baseline in turn (its final return the target), best
    first: what the one ratio against the best hides when the best is far ahead of the rest."""
    if memo not in curves:
        return {}
    pool = comparable_baselines(curves)
    order = sorted(pool, key=lambda m: -final_return(pool[m]))
    return {m: sample_efficiency(curves, memo, against=m) for m in order}


def ratios_by_ablation(curves: dict[str, Curve], memo: str = "memo") -> dict[str, Ratio]:
    """MeMo's ratio against each of its ablations that ran (spec.ABLATIONS; the ablation's final
    return the target, its budget over MeMo's first crossing), the best ablation first: the
    paper's ablation figure as numbers."""
    if memo not in curves:
        return {}
    order = sorted((m for m in ABLATIONS if m in curves), key=lambda m: -final_return(curves[m]))
    return {m: sample_efficiency(curves, memo, against=m) for m in order}


def sample_efficiency(curves: dict[str, Curve], memo: str = "memo", against: str | None = None) -> Ratio:
    """The paper's ratio, and the first-crossing one, of method `memo` to the best baseline (or
    to the baseline `against`)."""
    best = best_baseline(curves) if against is None else against
    if best is None:
        return Ratio(None, reason="no baseline in this experiment")
    base = curves[best]
    target, budget = final_return(base), float(base.steps[-1])
    base_steps = first_crossing(base, target)
    if memo not in curves:
        return Ratio(None, baseline=best, target=target, budget=budget, reason="no MeMo run")
    c = curves[memo]
    memo_steps, res = first_crossing(c, target), resolution(c)
    common = dict(baseline=best, target=target, budget=budget, baseline_steps=base_steps, resolution=res)
    if memo_steps is None:
        whose = "the best baseline's" if against is None else f"{best}'s"
        return Ratio(None, memo_steps=None, reason=f"MeMo never reached {whose} final return", **common)
    bound = memo_steps <= float(c.steps[0])
    base_first = base_steps is not None and base_steps <= float(base.steps[0])
    crossing, note = None, ""
    if base_steps is None:
        note = "the baseline's smoothed curve never reaches its own final return (its seeds end apart)"
    elif bound and base_first:
        note = "both reach it at their first logged rollout"
    else:
        crossing = base_steps / memo_steps
        note = "lower bound" if bound else "upper bound" if base_first else ""
    return Ratio(
        budget / memo_steps,
        bound=bound,
        memo_steps=memo_steps,
        crossing=crossing,
        crossing_note=note,
        **common,
    )


def _x(value: float) -> str:
    return f"{value:.2f}x"


def _res(r: Ratio) -> str:
    return f"{r.resolution:,.0f}" if r.resolution else "unknown"


def format_ratio(r: Ratio, markdown: bool = True) -> str:
    """The paper's ratio as printed everywhere: bold only when measured, '>=' when a bound."""
    if r.value is None:
        return f"not defined ({r.reason})"
    if r.bound:
        return (
            f">= {_x(r.value)} (a bound: MeMo's first logged rollout already reaches it; "
            f"the log's resolution is {_res(r)} steps)"
        )
    return f"**{_x(r.value)}**" if markdown else _x(r.value)


def format_crossing_ratio(r: Ratio) -> str:
    """The first-crossing ratio, never bold: it is a secondary number."""
    if r.crossing is None:
        return "not defined" + (f" ({r.crossing_note or r.reason})" if (r.crossing_note or r.reason) else "")
    if r.crossing_note == "lower bound":
        return f">= {_x(r.crossing)} (a bound: MeMo's first logged rollout already reaches it)"
    if r.crossing_note == "upper bound":
        return f"<= {_x(r.crossing)} (a bound: the baseline's first logged rollout already reaches it)"
    return _x(r.crossing)


def ratio_lines(r: Ratio, markdown: bool = True, baseline_name: str | None = None) -> list[str]:
    """The two ratio sentences, with their definitions and the log's resolution."""
    name = baseline_name or r.baseline or "the best baseline"

    def steps(x):
        return "never" if x is None else f"{x:,.0f}"

    head = "MeMo's sample-efficiency ratio to the best baseline"
    if r.baseline is None:
        return [f"{head}: {format_ratio(r, markdown)}"]
    paper = (
        f"{head} ({PAPER_RATIO}, the paper's: {name}'s whole budget, {steps(r.budget)} env steps, "
        f"over the {'' if r.memo_steps is None else steps(r.memo_steps) + ' '}steps MeMo's smoothed "
        f"curve needs to first reach {name}'s "
        f"final return{'' if r.target is None else f' {r.target:.2f}'}): {format_ratio(r, markdown)}"
    )
    lines = [paper]
    if r.value is not None:
        lines.append(
            f"Log resolution: one rollout = {_res(r)} env steps (num_envs x rollout steps, read from "
            "the curve spacing)."
        )
        lines.append(
            f"{CROSSING_RATIO[0].upper()}{CROSSING_RATIO[1:]} ({name}'s own first crossing of its final "
            f"return on its smoothed curve, {steps(r.baseline_steps)}, over MeMo's, "
            f"{steps(r.memo_steps)}): {format_crossing_ratio(r)}"
        )
    return lines


@dataclass(frozen=True)
class Row:
    method: str
    final: float
    final_std: float
    steps_to_best_baseline: float | None  # first crossing of the best baseline's final (smoothed)
    seeds: int  # seeds in the curve
    seeds_done: int | None = None  # finished seeds (done marker), when known
    seeds_planned: int | None = None
    end: float | None = None  # the last step of the method's mean curve


def comparison(curves: dict[str, Curve]) -> tuple[list[Row], str | None, Ratio]:
    """Rows per method, the best baseline's name, and MeMo's sample efficiency to it (`Ratio`:
    the paper's ratio in `.value`, see `sample_efficiency`)."""
    ratio = sample_efficiency(curves)
    rows = [
        Row(
            method,
            final_return(c),
            final_std(c),
            first_crossing(c, ratio.target) if ratio.target is not None else None,
            c.seeds,
            end=float(c.steps[-1]),
        )
        for method, c in curves.items()
    ]
    return rows, ratio.baseline, ratio


def seeds_done_text(row: Row) -> str:
    if row.seeds_planned is None:
        return str(row.seeds)
    done = row.seeds_done or 0
    return f"{done}/{row.seeds_planned}" + (" (incomplete)" if done < row.seeds_planned else "")


def markdown_table(
    title: str,
    rows: list[Row],
    best: str | None,
    ratio: Ratio,
    budget: str,
    notes: list[str] | tuple[str, ...] = (),
    against: dict[str, Ratio] | None = None,
    ablations: dict[str, Ratio] | None = None,
) -> str:
    """One comparison: the table, how its numbers are defined, the ratios (and, given `against`,
    MeMo's against each baseline: `ratios_by_baseline`; given `ablations`, against each of its
    ablations: `ratios_by_ablation`), then `notes`."""

    def fmt(x):
        return "never" if x is None else f"{x:,.0f}"

    tracked = any(r.seeds_planned is not None for r in rows)
    seeds = {r.seeds for r in rows}
    n = seeds.pop() if len(seeds) == 1 else None
    over = f"{n} seed{'s' * (n != 1)}" if n else "each method's seeds (column 'seeds')"
    lines = [
        f"### {title}",
        "",
        budget,
        "",
        f"Best baseline: **{best or 'none run'}**"
        + (f" (final return {next(r.final for r in rows if r.method == best):.2f})" if best else ""),
        "",
        f"Final return: mean of the last {FINAL_WINDOW} rollouts per seed, then mean +- std over {over} "
        "(the std of the seeds' finals, population form: divided by n, not n - 1). "
        f"Steps to reach: the first step at which the method's mean curve, smoothed per seed with a "
        f"trailing moving average over {FINAL_WINDOW} rollouts, reaches the best baseline's final return.",
        "",
    ]
    if tracked:
        lines += [
            "| method | final return (mean +- std) | seeds | seeds done | last step "
            "| env steps to reach best baseline's final (smoothed) |",
            "| --- | --- | --- | --- | --- | --- |",
        ]
        lines += [
            f"| {r.method} | {r.final:.2f} +- {r.final_std:.2f} | {r.seeds} | {seeds_done_text(r)} "
            f"| {fmt(r.end)} | {fmt(r.steps_to_best_baseline)} |"
            for r in rows
        ]
    else:
        lines += [
            "| method | final return (mean +- std) | seeds | env steps to reach best baseline's final (smoothed) |",
            "| --- | --- | --- | --- |",
        ]
        lines += [
            f"| {r.method} | {r.final:.2f} +- {r.final_std:.2f} | {r.seeds} | {fmt(r.steps_to_best_baseline)} |"
            for r in rows
        ]
    lines += [""] + [x for line in ratio_lines(ratio) for x in (line, "")]
    table = baseline_ratio_table(against or {})
    lines += table + [""] * bool(table)
    memo_final = next((r.final for r in rows if r.method == "memo"), None)
    table = ablation_ratio_table(ablations or {}, memo_final)
    lines += table + [""] * bool(table)
    for note in notes:
        lines += [note, ""]
    return "\n".join(lines).rstrip("\n") + "\n"


def baseline_ratio_table(ratios: dict[str, Ratio]) -> list[str]:
    """MeMo against each baseline as Markdown lines (none for fewer than two baselines: the one
    ratio above says it all). Never bold: the headline ratio is the best baseline's."""
    if len(ratios) < 2:
        return []
    lines = [
        f"MeMo against each baseline ({PAPER_RATIO}, as above: the baseline's whole budget over the "
        "steps MeMo's smoothed curve needs to first reach that baseline's final return):",
        "",
        "| baseline | its final return | MeMo's smoothed curve first reaches it at | ratio |",
        "| --- | --- | --- | --- |",
    ]
    lines += [
        f"| {name} | {r.target:.2f} | {_reach(r)} | {format_short_ratio(r)} |" for name, r in ratios.items()
    ]
    return lines


def _reach(r: Ratio) -> str:
    """Where MeMo's smoothed curve first reaches the ratio's target: steps, or "never"."""
    return "never" if r.memo_steps is None else f"{r.memo_steps:,.0f}"


def ablation_ratio_table(ratios: dict[str, Ratio], memo_final: float | None) -> list[str]:
    """MeMo against each of its ablations as Markdown lines (none without an ablation): what the
    part the ablation changes is worth, in final return and in steps."""
    if not ratios or memo_final is None:
        return []
    lines = [
        f"MeMo against its ablations ({PAPER_RATIO}, as for the baselines: the ablation's whole budget "
        "over the steps MeMo's smoothed curve needs to first reach the ablation's final return; "
        "MeMo's final return minus the ablation's):",
        "",
        "| ablation | its final return | MeMo's final minus it | MeMo's smoothed curve first reaches it at | ratio |",
        "| --- | --- | --- | --- | --- |",
    ]
    lines += [
        f"| {name} | {r.target:.2f} | {memo_final - r.target:+.2f} | {_reach(r)} | {format_short_ratio(r)} |"
        for name, r in ratios.items()
    ]
    return lines


def format_short_ratio(r: Ratio) -> str:
    """The paper's ratio in a table cell or a clause: plain, '>= X (a bound)', or 'not defined'."""
    if r.value is None:
        return "not defined"
    return f">= {_x(r.value)} (a bound)" if r.bound else _x(r.value)


def write_curves_csv(path: Path, curves: dict[str, Curve]) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["method", "steps", "mean", "std", "seeds", "smoothed"])
        for method, c in curves.items():
            for s, m, sd, sm in zip(c.steps, c.mean, c.std, smoothed(c), strict=True):
                w.writerow([method, f"{s:.0f}", f"{m:.4f}", f"{sd:.4f}", c.seeds, f"{sm:.4f}"])


def plot_curves(path: Path, title: str, curves: dict[str, Curve]) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    draw_curves(ax, title, curves)
    # two lines: on one, the label is taller than the 4-inch axes and is cut at both ends
    ax.set_ylabel(f"return (no action penalty)\ndashed: {FINAL_WINDOW}-rollout average")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def draw_curves(
    ax, title: str, curves: dict[str, Curve], fontsize: int = 8, colors: dict | None = None
) -> None:
    """Each method's mean +- std over seeds, and dashed its FINAL_WINDOW-rollout average.
    `colors`: method -> colour, so a figure grid gives a method one colour throughout."""
    for method, c in curves.items():
        color = (colors or {}).get(method)
        (line,) = ax.plot(c.steps, c.mean, label=f"{method} (n={c.seeds})", alpha=0.6, color=color)
        ax.fill_between(c.steps, c.mean - c.std, c.mean + c.std, alpha=0.15, color=line.get_color())
        ax.plot(c.steps, smoothed(c), color=line.get_color(), linestyle="--", linewidth=1)
    ax.set_xlabel("environment steps on the transfer robot")
    ax.set_title(title, fontsize=fontsize + 2)
    ax.legend(fontsize=fontsize)
    ax.grid(alpha=0.3)
