"""Matrix files (memo.experiments.matrix): the shipped matrix names every shipped spec, its
stages queue their jobs in priority order, bad files are named, and a dry run runs nothing.
The Ray run of a matrix is in test_experiment_ray.py."""

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from memo.errors import RunError
from memo.experiments.matrix import load_matrix
from memo.experiments.runner import Stage, plan_stages, queue_stages

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENTS = ROOT / "experiments"
SHIPPED = EXPERIMENTS / "matrix" / "all.yaml"
SIDE = {"centipede-6-to-12-long-imitation.yaml"}  # a side experiment of the earlier settings, run on its own


def test_the_shipped_matrix_runs_every_shipped_spec_and_overviews_them():
    grid = load_matrix(SHIPPED)
    named = {Path(spec.source).name for stage in grid.stages for spec in stage.specs}
    shipped = {p.name for p in EXPERIMENTS.glob("*.yaml")} - SIDE
    assert named == shipped
    assert sorted(p.name for p, _ in grid.overview) == sorted(shipped)


def test_the_matrix_script_runs_the_shipped_matrix():
    script = (EXPERIMENTS / "run_matrix.sh").read_text()
    assert re.search(r"memo experiment matrix experiments/matrix/all\.yaml --scale cpu", script)


def test_stages_queue_every_job_once_after_what_it_needs_and_before_later_stages(tmp_path):
    grid = load_matrix(SHIPPED)
    per_stage = queue_stages(grid.stages, plan_stages(grid.stages, "cpu", tmp_path))
    seen: set = set()
    for stage, queued in zip(grid.stages, per_stage, strict=True):
        for item in queued:
            assert item.key not in seen, f"{item.key} queued twice"
            assert set(item.needs) <= seen | {q.key for q in queued}, (
                f"{item.job.name} needs a later stage's job"
            )
            seen.add(item.key)
        if stage.methods is not None:  # the stage's methods, and the experts they need
            assert {q.job.method for q in queued} <= {*stage.methods, ""}, stage.title
    flat = [item for queued in per_stage for item in queued]
    order = {item.key: i for i, item in enumerate(flat)}
    assert all(order[need] < order[item.key] for item in flat for need in item.needs)
    # stage 1 runs the main comparison method by method, experts first; the centipede's graph stage only them
    assert [q.job.method for q in per_stage[0]][:1] == [""]
    graph = next(i for i, s in enumerate(grid.stages) if s.methods == ("nervenet", "metamorph"))
    assert {q.job.method for q in per_stage[graph]} == {"nervenet", "metamorph"}


def test_the_shipped_stages_leave_no_job_of_their_specs_out(tmp_path):
    """A stage that names its methods must not drop a spec's other methods from the matrix."""
    from memo.experiments.plan import job_dir, plan

    grid = load_matrix(SHIPPED)
    queued = {
        q.key for stage in queue_stages(grid.stages, plan_stages(grid.stages, "cpu", tmp_path)) for q in stage
    }
    specs = {spec.name: spec for stage in grid.stages for spec in stage.specs}
    for name, spec in specs.items():
        root = tmp_path / name / "cpu"
        missing = [job.name for job in plan(spec, "cpu", root) if job_dir(root, job) not in queued]
        assert not missing, f"{name}: no stage runs {missing}"


def test_a_job_an_earlier_stage_queued_keeps_its_place(tmp_path):
    later = load_matrix(SHIPPED).stages[0].specs  # the further pairs: their main comparison
    c4 = next(s for s in later if s.name == "centipede-6-to-4")
    stages = [Stage((c4,), methods=("memo",), title="one"), Stage((c4,), title="all")]
    first, second = queue_stages(stages, plan_stages(stages, "cpu", tmp_path))
    names = [q.job.name for q in first]
    assert names and all("memo" in n or "expert" in n for n in names)
    assert not {q.key for q in first} & {q.key for q in second}
    assert {q.job.method for q in second} == set(c4.methods) - {"memo"}


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "m.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "text, expected",
    [
        ("stages: []\n", r"m\.yaml: stages: .*at least 1"),
        (
            "stages:\n  - {title: a, specs: [nowhere.yaml]}\n",
            r"m\.yaml: stages\.0\.specs\.0: 'nowhere\.yaml' not found",
        ),
        (
            "stages:\n  - {title: a, specs: [SPEC], methods: [nervenet]}\n",
            r"stages\.0\.methods: nervenet: not a method",
        ),
        ("stages:\n  - {title: a, specs: [SPEC], methods: [memo-typo]}\n", r"stages\.0\.methods\.0: "),
        ("stages:\n  - {title: a, specs: [SPEC], order: fast}\n", r"stages\.0\.order: "),
        ("stages:\n  - {title: a, specs: [SPEC], seeds: [1]}\n", r"stages\.0\.seeds: Extra inputs"),
        (
            "stages:\n  - {title: a, specs: [SPEC]}\noverview: [gone.yaml]\n",
            r"overview\.0: 'gone\.yaml' not found",
        ),
    ],
)
def test_a_bad_matrix_file_names_the_file_and_the_field(tmp_path, text, expected):
    spec = EXPERIMENTS / "swimmer-6-to-12.yaml"  # its methods: no graph baselines
    path = _write(tmp_path, text.replace("SPEC", str(spec)))
    with pytest.raises(RunError, match=expected):
        load_matrix(path)


def test_a_missing_matrix_file_is_named(tmp_path):
    with pytest.raises(RunError, match=r"nothing\.yaml: matrix file not found"):
        load_matrix(tmp_path / "nothing.yaml")


@pytest.mark.parametrize("relative", [False, True], ids=["absolute-runs", "relative-runs"])
def test_a_dry_run_lists_each_stages_jobs_and_runs_nothing(tmp_path, monkeypatch, relative):
    """The shared pretraining's folder is absolute; a relative --runs lists it the same."""
    from memo.cli import app

    spec = EXPERIMENTS / "centipede-6-to-4.yaml"
    path = _write(
        tmp_path,
        f"stages:\n  - {{title: first, specs: [{spec}], methods: [memo]}}\n  - {{title: rest, specs: [{spec}]}}\n",
    )
    runs = tmp_path / "runs"
    monkeypatch.chdir(tmp_path)
    given = "runs" if relative else str(runs)
    result = CliRunner().invoke(
        app, ["experiment", "matrix", str(path), "--scale", "smoke", "--runs", given, "--dry-run"]
    )
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert re.fullmatch(r"stage 1/2: first: \d+ jobs to run", lines[0])
    assert "  centipede-6-to-12/smoke/pretrain/seed0/expert" in lines
    assert "  centipede-6-to-4/smoke/transfer/centipede-4/memo/seed0" in lines
    rest = lines.index(next(line for line in lines if line.startswith("stage 2/2: rest")))
    assert all("/memo/" not in line for line in lines[rest:])
    assert not runs.exists()


def test_status_tells_how_far_each_stage_is_and_runs_nothing(tmp_path):
    """Per stage: its jobs done, running, interrupted and not started (a job two stages select
    under the first), and how far a begun one is, from its checkpoint."""
    import torch

    from memo.cli import app
    from memo.experiments.runner import DONE_MARKER, job_lock
    from memo.experiments.storage import file_lock
    from memo.runs.files import CHECKPOINT_FORMAT, REQUIRED_KEYS

    spec = EXPERIMENTS / "centipede-6-to-4.yaml"
    path = _write(
        tmp_path,
        f"stages:\n  - {{title: first, specs: [{spec}], methods: [memo]}}\n  - {{title: rest, specs: [{spec}]}}\n",
    )
    runs = tmp_path / "runs"
    pretrain, target = (
        runs / "centipede-6-to-12/smoke/pretrain",
        runs / "centipede-6-to-4/smoke/transfer/centipede-4",
    )
    (pretrain / "seed0/expert").mkdir(parents=True)
    (pretrain / "seed0/expert" / DONE_MARKER).write_text("{}")
    checkpoint = {**dict.fromkeys(REQUIRED_KEYS), "format": CHECKPOINT_FORMAT, "global_step": 1024}
    for begun in ("memo/seed0", "rl-mlp/seed0"):  # the first stage's and the second's
        (target / begun / "checkpoints").mkdir(parents=True)
        torch.save(checkpoint, target / begun / "checkpoints/latest.pt")
    grid = load_matrix(path)
    running = next(
        j for _, _, jobs in plan_stages(grid.stages, "smoke", runs)[1] for j in jobs if "rl-mlp" in j.name
    )
    with file_lock(job_lock(runs / "centipede-6-to-4/smoke", running)):
        result = CliRunner().invoke(
            app, ["experiment", "matrix", str(path), "--scale", "smoke", "--runs", str(runs), "--status"]
        )
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    first = re.fullmatch(
        r"stage 1/2: first: 1 done, 0 running, 1 interrupted, (\d+) not started; \d+ jobs without an estimate",
        lines[0],
    )
    assert first, lines[0]  # the expert's marker records no CPU time: nothing to estimate from
    assert lines[1].startswith("  centipede-6-to-4/smoke/transfer/centipede-4/memo/seed0 at 1,024 of ")
    rest = lines.index(next(line for line in lines if line.startswith("stage 2/2: rest")))
    assert re.match(r"stage 2/2: rest: 0 done, 1 running, 0 interrupted, \d+ not started", lines[rest])
    assert lines[rest + 1].endswith(" steps (running)") and "/rl-mlp/seed0 at 1,024" in lines[rest + 1]
    # the expert done is the first stage's (its memo needs it): not counted again in the second
    assert all("expert" not in line for line in lines[rest:])
    assert re.fullmatch(r"the whole matrix: \d+ jobs without an estimate \(--measured FILE prices them: .*\)",
                        lines[-1])  # fmt: skip
    assert sorted(p.name for p in runs.iterdir()) == [
        "centipede-6-to-12",
        "centipede-6-to-4",
    ]  # nothing written


def test_status_estimates_each_stage_from_the_jobs_any_stage_finished(tmp_path):
    """A stage's unfinished jobs cost what the finished jobs of their experiment, method and
    stage took (here seed 0's MeMo pipeline prices the other seeds'); the whole matrix's line
    adds every stage's."""
    from memo.experiments.runner import DONE_MARKER
    from memo.experiments.status import matrix_status_lines

    spec = EXPERIMENTS / "centipede-6-to-4.yaml"
    path = _write(
        tmp_path,
        f"stages:\n  - {{title: first, specs: [{spec}], methods: [memo]}}\n  - {{title: rest, specs: [{spec}]}}\n",
    )
    runs = (tmp_path / "runs").absolute()
    grid = load_matrix(path)
    planned = plan_stages(grid.stages, "smoke", runs)
    first_jobs = [(root, job) for _, root, jobs in planned[0] for job in jobs]
    finished = [(root, job) for root, job in first_jobs if "seed0" in job.name.split("/")]
    assert len(finished) == 3 and len(first_jobs) > 3
    for root, job in finished:  # seed 0's whole MeMo pipeline: expert, imitation, transfer
        where = Path(job.home or root) / job.name
        where.mkdir(parents=True)
        cpu_s = 3600.0 if job.name.startswith("transfer/") else 360.0
        (where / DONE_MARKER).write_text(json.dumps({"ok": True, "resumed": False, "cpu_s": cpu_s}))
    lines = matrix_status_lines([s.title for s in grid.stages], planned, runs)
    unfinished = [j for r, j in first_jobs if (r, j) not in finished]
    hours = sum(1.0 if j.name.startswith("transfer/") else 0.1 for j in unfinished)
    assert lines[0].endswith(f"; ~{hours:.1f} core-h left for {len(unfinished)} jobs"), lines[0]
    whole = re.fullmatch(r"the whole matrix: ~([\d.]+) core-h left for (\d+) jobs, (\d+) without an estimate.*",
                         lines[-1])  # fmt: skip
    assert whole and float(whole[1]) >= hours and int(whole[2]) >= len(unfinished), lines[-1]


@pytest.mark.parametrize("relative", [False, True], ids=["absolute-runs", "relative-runs"])
def test_a_pretraining_two_specs_share_is_queued_once(tmp_path, monkeypatch, relative):
    """centipede-6-to-4 takes its pretraining from centipede-6-to-12 (pretraining_from): with
    both in the matrix, each pretraining job is queued once, whatever the form of --runs (twice
    would run it twice, at once, into one folder)."""
    from memo.cli import app

    specs = ", ".join(str(EXPERIMENTS / n) for n in ("centipede-6-to-12.yaml", "centipede-6-to-4.yaml"))
    path = _write(tmp_path, f"stages:\n  - {{title: both, specs: [{specs}]}}\n")
    monkeypatch.chdir(tmp_path)
    given = "runs" if relative else str(tmp_path / "runs")
    result = CliRunner().invoke(
        app, ["experiment", "matrix", str(path), "--scale", "smoke", "--runs", given, "--dry-run"]
    )
    assert result.exit_code == 0, result.output
    jobs = [line.strip() for line in result.output.splitlines()[1:]]
    assert "centipede-6-to-12/smoke/pretrain/seed0/expert" in jobs
    assert len(jobs) == len(set(jobs)), sorted(j for j in jobs if jobs.count(j) > 1)


def test_run_with_several_specs_is_one_stage(monkeypatch, tmp_path):
    """`memo experiment run A B --order method --methods M` is the one-stage matrix."""
    from memo.cli import app
    from memo.experiments import runner

    seen = []
    monkeypatch.setattr(runner, "run_stages", lambda stages, *args: seen.append(stages) or [])
    specs = [str(EXPERIMENTS / n) for n in ("centipede-6-to-4.yaml", "centipede-6-to-24.yaml")]
    result = CliRunner().invoke(
        app, ["experiment", "run", *specs, "--runs", str(tmp_path), "--order", "method", "--methods", "memo"]
    )
    assert result.exit_code == 0, result.output
    (stage,) = seen[0]
    assert [s.name for s in stage.specs] == ["centipede-6-to-4", "centipede-6-to-24"]
    assert stage.order == "method" and stage.methods == ("memo",)
