"""`memo experiment run|report|robustness`: parses arguments and calls memo.experiments."""

from __future__ import annotations

import os
from pathlib import Path

import typer
from rich.console import Console
from rich.markup import escape

from memo.errors import RunError

app = typer.Typer(add_completion=False, no_args_is_help=True, help="The structure-transfer comparison.")
console = Console(stderr=True)

SCALE = typer.Option("smoke", help="smoke | cpu | paper (budgets named in the spec)")
ROOT = typer.Option(None, help="where runs go (default runs/experiments/<name>/<scale>)")
STORAGE = typer.Option(
    None,
    help="where the runs live when the jobs share no disk: a directory (NFS) or an fsspec URL such as "
    "s3://bucket/prefix (default: --root, every job working in it; docs/CLUSTER.md)",
)


def _fail(err: Exception) -> None:
    """One error line: soft-wrapped (paths stay copyable) and with markup escaped, as memo's CLI."""
    console.print(f"[red]error:[/red] {escape(str(err))}", soft_wrap=True, highlight=False)
    raise typer.Exit(1)


MEASURED = typer.Option(
    None,
    help="CPU seconds of one PPO update per policy, robot, task and rollout, measured (a JSON file "
    "benchmarks/matrix_cost.py --measured writes; docs/results/matrix-measured.json): prices the "
    "jobs that no finished job prices",
)
RUNS = typer.Option(
    None, help="with several specs: their runs, RUNS/<name>/<scale> (default runs/experiments)"
)
DEFAULT_RUNS = Path("runs/experiments")


def _root(spec, scale: str, root: Path | None, runs: Path | None = None) -> Path:
    """--root when given, else RUNS/<name>/<scale> (the default layout)."""
    return root if root is not None else (runs or DEFAULT_RUNS) / spec.name / scale


def _load_specs(paths: list[Path], root: Path | None, storage: str | None = None) -> list:
    """The specs; --root and --storage name one experiment's runs, so several specs refuse them."""
    from memo.experiments import load_experiment

    specs = [load_experiment(p) for p in paths]
    if len(specs) > 1 and (root is not None or storage is not None):
        raise RunError(
            "--root and --storage name one experiment's runs; with several specs give --runs (each "
            "spec's runs in RUNS/<name>/<scale>), or give the specs one at a time"
        )
    return specs


def _under(path: Path, runs: Path) -> Path | None:
    """`path` relative to RUNS, None if it is not under it (a pretraining home is absolute
    whether RUNS was given relative or not)."""
    path, runs = path.absolute(), runs.absolute()
    return path.relative_to(runs) if path.is_relative_to(runs) else None


def _job_progress(runs: Path):
    """A line per finished job: its run folder under RUNS where several specs run (their job
    names repeat: every spec has a pretrain/seed0/expert), else its name."""

    def progress(result, done, total, key=None):
        name = (isinstance(key, Path) and _under(key, runs)) or result.name
        state = "ok" if result.ok else f"FAILED ({result.error})"
        console.print(f"[{done}/{total}] {name}: {state} in {result.wall_s:.0f} s", soft_wrap=True)

    return progress


@app.command()
def run(
    spec_paths: list[Path] = typer.Argument(..., help="experiment YAML(s) (experiments/*.yaml)"),
    scale: str = SCALE,
    root: Path = ROOT,
    runs: Path = RUNS,
    address: str = typer.Option(None, help="address of an existing Ray cluster (default: start a local one)"),
    num_cpus: int = typer.Option(None, help="local Ray CPUs (default: all); one job per CPU"),
    storage: str = STORAGE,
    push_every: float = typer.Option(30.0, help="with --storage: seconds between checkpoint pushes"),
    order: str = typer.Option(
        "spec",
        help="with several specs, the order jobs start in: spec (spec by spec, each method by method) "
        "or method (method by method across the specs: every spec's main comparison first)",
    ),
    methods: list[str] = typer.Option(
        None,
        help="only these methods (repeat the flag) and the jobs they need; a later run without it "
        "adds the rest, reusing what is done",
    ),
):
    """Pretrain once, run every (method, seed) transfer in parallel on Ray; rerun to resume.
    Several specs run in one Ray session (the cores stay busy across them), each in
    RUNS/<name>/<scale>."""
    from memo.experiments.runner import ORDERS, run_experiment, run_experiments

    try:
        if order not in ORDERS:
            raise RunError(f"--order {order!r}: one of {', '.join(ORDERS)}")
        specs = _load_specs(spec_paths, root, storage)
        if len(specs) > 1:
            where = runs or DEFAULT_RUNS
            for summary in run_experiments(
                specs, scale, where, address, num_cpus, _job_progress(where), order, methods or None
            ):
                console.print(
                    f"{summary['experiment']}: {summary['ran']} jobs run (a shared one counted in each "
                    f"spec that plans it), {summary['reused']} reused; runs in {where}"
                )
            return
        spec = specs[0]
        where = _root(spec, scale, root, runs)
        summary = run_experiment(
            spec, scale, where, address, num_cpus, _job_progress(where), storage, push_every, methods or None
        )
    except RunError as err:
        _fail(err)
    console.print(
        f"{summary['ran']} jobs run, {summary['reused']} reused, wall {summary['wall_s']} s, "
        f"cores busy {summary['core_busy_share']}; runs in {storage or where}"
    )


@app.command()
def matrix(
    matrix_path: Path = typer.Argument(..., help="matrix YAML (experiments/matrix/all.yaml)"),
    scale: str = SCALE,
    runs: Path = RUNS,
    address: str = typer.Option(None, help="address of an existing Ray cluster (default: start a local one)"),
    num_cpus: int = typer.Option(None, help="local Ray CPUs (default: all); one job per CPU"),
    dry_run: bool = typer.Option(
        False, "--dry-run", help="print each stage's jobs to run, in order; run nothing"
    ),
    status: bool = typer.Option(
        False,
        "--status",
        help="print how far each stage is (jobs done, running, begun) and its CPU time left; run nothing",
    ),
    measured: Path = MEASURED,
):
    """Every stage of a matrix file in one Ray session, a stage's jobs before the next stage's
    (a core a stage's last jobs leave free takes the next stage's first), then the overview
    across its specs; rerun to resume. Runs in RUNS/<name>/<scale>, the overview in RUNS."""
    from memo.experiments.matrix import load_matrix
    from memo.experiments.runner import plan_stages, queue_stages, run_stages

    where = runs or DEFAULT_RUNS
    try:
        grid = load_matrix(matrix_path)
        if status:
            from memo.experiments.status import matrix_status_lines, read_measured

            titles = [stage.title for stage in grid.stages]
            planned = plan_stages(grid.stages, scale, where)
            lines = matrix_status_lines(titles, planned, Path(where).absolute(), read_measured(measured))
            typer.echo("\n".join(lines))
            return
        if dry_run:
            queue = queue_stages(grid.stages, plan_stages(grid.stages, scale, where))
            typer.echo("\n".join(_stage_lines(grid.stages, queue, where)))
            return

        for i, stage in enumerate(grid.stages, 1):
            console.print(f"stage {i}/{len(grid.stages)}: {stage.title}", soft_wrap=True)
        for summary in run_stages(grid.stages, scale, where, address, num_cpus, _job_progress(where)):
            console.print(f"{summary['experiment']}: {summary['ran']} jobs run, {summary['reused']} reused")
        paths, specs = zip(*grid.overview, strict=True)
        path = _report_many(list(paths), list(specs), scale, where, None, [])
    except RunError as err:
        _fail(err)
    console.print(f"overview in {path}; runs in {where}")


def _stage_lines(stages, queued, runs: Path) -> list[str]:
    """Per stage, its title and the jobs it queues (their run folders under RUNS), in the order
    they start."""
    lines = []
    for i, (stage, jobs) in enumerate(zip(stages, queued, strict=True), 1):
        lines.append(f"stage {i}/{len(stages)}: {stage.title}: {len(jobs)} jobs to run")
        lines += [f"  {_under(q.key, runs) or q.key}" for q in jobs]
    return lines


@app.command()
def report(
    spec_paths: list[Path] = typer.Argument(..., help="experiment YAML(s); several: also an overview"),
    scale: str = SCALE,
    root: Path = ROOT,
    runs: Path = RUNS,
    out: Path = typer.Option(
        None,
        help="where the report goes (one spec: default ROOT/report; several: the overview, default RUNS)",
    ),
    storage: str = STORAGE,
    published: list[Path] = typer.Option(
        None,
        help="with several specs: a folder of published reports (<folder>/<spec name>/, as "
        "docs/results/faithful); a spec with no runs under RUNS is read from it (repeatable)",
    ),
):
    """Mean +- std curves per method (PNG, CSV) and the comparison table (Markdown). With
    --storage, the finished runs are first copied from storage into --root. With several specs,
    each gets its report and OVERVIEW.md (one table of every pair x method, a grid of curves)
    is written across them."""
    try:
        specs = _load_specs(spec_paths, root, storage)
        if len(specs) == 1:
            given = root if root is not None or runs is None else _root(specs[0], scale, None, runs)
            path = _report_one(spec_paths[0], specs[0], scale, given, storage, out)
        else:
            path = _report_many(spec_paths, specs, scale, runs or DEFAULT_RUNS, out, published or [])
    except RunError as err:
        _fail(err)
    typer.echo(path.read_text())
    console.print(f"report in {path}")


def _report_one(
    spec_path: Path, spec, scale: str, root: Path | None, storage: str | None, out: Path | None = None
) -> Path:
    from memo.experiments.reporting import write_report
    from memo.experiments.runner import pull_experiment
    from memo.experiments.storage import storage_apart

    where = _root(spec, scale, root)
    command = f"memo experiment report {spec_path} --scale {scale}" + (f" --root {root}" if root else "")
    store = storage_apart(storage, where)
    if store is not None:
        command += f" --storage {storage}"
        pull_experiment(spec, scale, where, store)
    if out is not None:
        command += f" --out {out}"
    return write_report(spec, scale, where, command, out)


def _report_many(
    spec_paths: list[Path], specs, scale: str, runs: Path, out: Path | None, published: list[Path]
) -> Path:
    from memo.experiments.overview import write_overview
    from memo.experiments.reporting import write_report

    command = f"memo experiment report {' '.join(map(str, spec_paths))} --scale {scale} --runs {runs}"
    for path, spec in zip(spec_paths, specs, strict=True):
        root = runs / spec.name / scale
        if root.is_dir():
            try:
                write_report(
                    spec, scale, root, f"memo experiment report {path} --scale {scale} --root {root}"
                )
            except RunError as err:  # nothing logged yet: the overview names it
                console.print(f"{spec.name}: {err}")
    command += "".join(f" --published {p}" for p in published) + (f" --out {out}" if out else "")
    return write_overview(specs, scale, runs, out or runs, command, published)


@app.command()
def status(
    spec_paths: list[Path] = typer.Argument(..., help="experiment YAML(s)"),
    scale: str = SCALE,
    root: Path = ROOT,
    runs: Path = RUNS,
    storage: str = STORAGE,
    measured: Path = MEASURED,
):
    """How far each experiment is (jobs done, running, interrupted and how far, failed, not
    started, per method, and the CPU time left); runs nothing. With --storage, as a cluster
    run's storage says it (one spec)."""
    from memo.experiments.status import StoredRuns, read_measured, status_lines
    from memo.experiments.storage import storage_apart

    try:
        costs = read_measured(measured)
        for spec in _load_specs(spec_paths, root, storage):
            where = _root(spec, scale, root, runs)
            store = storage_apart(storage, where)
            cores = 0 if store else os.cpu_count() or 1  # a cluster's cores are not this machine's
            lines = status_lines(spec, scale, where, store and StoredRuns(store), costs, cores)
            typer.echo("\n".join(lines))
    except RunError as err:
        _fail(err)


@app.command()
def robustness(
    spec_path: Path = typer.Argument(..., help="experiment YAML"),
    scale: str = SCALE,
    root: Path = ROOT,
    episodes: int = typer.Option(16, help="deterministic episodes per run and condition"),
    seed: int = typer.Option(
        12_345, help="seed of the evaluation envs, and of the draw of the broken joints"
    ),
    out: Path = typer.Option(None, help="where ROBUSTNESS.md and robustness.csv go (default ROOT)"),
):
    """Every finished transfer run's final policy under sensor noise, no joint velocities, 50%
    actuators and 10% broken joints, no further training: one table per pair (docs/ROBUSTNESS.md).
    Results are cached in each run's directory; a rerun evaluates only what is new."""
    from memo.experiments import load_experiment
    from memo.experiments.robustness import CSV_NAME, write_robustness

    def progress(p, done, total):
        if p.skipped:
            line = f"[{done}/{total}] {p.name}: skipped, {p.skipped}"
        else:
            line = (
                f"[{done}/{total}] {p.name} (step {p.step:,}): {p.evaluated} conditions evaluated, "
                f"{p.cached} cached, {p.wall_s:.0f} s"
            )
        console.print(escape(line), soft_wrap=True, highlight=False)

    try:
        spec = load_experiment(spec_path)
        where = _root(spec, scale, root)
        command = f"memo experiment robustness {spec_path} --scale {scale}" + (
            f" --root {root}" if root else ""
        )
        command += f" --episodes {episodes} --seed {seed}" + (f" --out {out}" if out else "")
        path, skipped = write_robustness(spec, scale, where, command, episodes, seed, progress, out)
    except RunError as err:
        _fail(err)
    typer.echo(path.read_text())
    if skipped:
        console.print(
            f"[yellow]{len(skipped)} unfinished transfer job(s) skipped[/yellow] (named in the table)"
        )
    console.print(f"robustness table in {path}, per-seed rows in {path.parent / CSV_NAME}", soft_wrap=True)
