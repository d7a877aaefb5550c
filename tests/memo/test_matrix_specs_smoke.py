"""The matrix's new shipped specs (further structure transfers, a damaged robot, task transfers,
the hybrid in the reference's layout) run end to end at a tiny scale: each reduced to seed 0,
MeMo and NerveNet (both transfer code paths), a few hundred steps, every job run in-process
through the `memo` CLI in plan order, the shared pretraining (pretraining_from) once; then the
report has every target."""

import json
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from memo.cli import app
from memo.experiments import load_experiment
from memo.experiments.plan import job_dir, plan
from memo.experiments.reporting import target_title, write_report
from memo.experiments.runner import DONE_MARKER, JobResult
from memo.transfer import ZERO_SHOT

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENTS = ROOT / "experiments"
NEW = [
    "centipede-6-to-24", "centipede-6-to-4", "centipede-6-to-12-broken", "claw-4-to-3",
    "centipede-6-task-transfer", "claw-4-cube-to-sphere", "ref-hybrid-6-to-10",
]  # fmt: skip
TINY = {
    "expert_steps": 256, "imitation_iterations": 1, "transfer_steps": 256, "num_envs": 2, "rollout_steps": 64,
    "transfer_rollout_steps": 64, "minibatches": 2, "imitation_steps": 32, "validation_episodes": 2,
}  # fmt: skip


def _reduced(name: str, work: Path) -> Path:
    """The shipped spec `name`, at seed 0, methods memo and nervenet, the TINY smoke budget, its
    paths absolute; its pretraining_from reduced the same way (written beside it)."""
    data = yaml.safe_load((EXPERIMENTS / f"{name}.yaml").read_text())
    base = EXPERIMENTS

    def absolute(p):
        return str((base / p).resolve())

    data.update(seeds=[0], methods=["memo", "nervenet"], scales={"smoke": TINY})
    data["train_robot"] = absolute(data["train_robot"])
    data["transfer_robots"] = [
        absolute(r) if isinstance(r, str) else {**r, "robot": absolute(r["robot"])}
        for r in data.get("transfer_robots", [])
    ]
    if "pretraining_from" in data:
        data["pretraining_from"] = _reduced(Path(data["pretraining_from"]).stem, work).name
    path = work / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _run_all(spec, root: Path) -> None:
    for job in plan(spec, "smoke", root):
        where = job_dir(root, job)
        if (where / DONE_MARKER).is_file():  # shared pretraining another spec ran
            continue
        result = CliRunner().invoke(app, [*job.args, "--quiet"])
        assert result.exit_code == 0, f"{job.name}: {result.output}"
        (where / DONE_MARKER).write_text(json.dumps(JobResult(job.name, True, False, 0.0, 0.0, "").__dict__))


@pytest.fixture(scope="module")
def ran(tmp_path_factory):
    work = tmp_path_factory.mktemp("matrix")
    runs = work / "runs"
    out = {}
    for name in NEW:
        spec = load_experiment(_reduced(name, work))
        _run_all(spec, runs / spec.name / "smoke")
        out[name] = spec
    return runs, out


@pytest.mark.parametrize("name", NEW)
def test_new_spec_runs_at_a_tiny_scale_and_reports_every_target(ran, name):
    runs, specs = ran
    spec = specs[name]
    root = runs / spec.name / "smoke"
    assert not (root / "pretrain").exists() or spec.pretraining_from is None  # shared: none of its own
    text = write_report(spec, "smoke", root, "test").read_text()
    for target in spec.targets():
        for method in spec.methods:
            run = root / "transfer" / target.name / method / "seed0"
            assert (run / "metrics.csv").is_file() and (run / ZERO_SHOT).is_file()
            config = yaml.safe_load((run / "config.yaml").read_text())
            assert config["task"] == target.task
            assert config["env_options"]["broken_joints"] == list(target.broken_joints)
        assert f"### {target_title(spec, target.name)}" in text
    assert text.count("### ") == len(spec.targets())
