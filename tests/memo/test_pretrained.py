"""export-pretrained and demo, end to end on tiny budgets (fixture: tests/conftest.py)."""

from pathlib import Path

import pytest
import torch
from typer.testing import CliRunner

from memo.cli import app
from memo.experiments import report

ROOT = Path(__file__).resolve().parents[2]
C6, C12 = str(ROOT / "robots/centipede-6.yaml"), str(ROOT / "robots/centipede-12.yaml")
TINY = ["--num-envs", "4", "--num-steps", "64", "--minibatches", "4", "--quiet"]


def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def test_export_holds_only_what_transfer_needs(tiny_pretrained):
    files = {str(p.relative_to(tiny_pretrained)) for p in tiny_pretrained.rglob("*") if p.is_file()}
    assert files == {
        "README.md",
        "config.yaml",
        "checkpoints/best.pt",
        "checkpoints/policy.json",
        "robot/partition.json",
        "robot/spec.yaml",
        "robot/robot.xml",
        "robot/scene.xml",
    }
    ckpt = torch.load(tiny_pretrained / "checkpoints/best.pt", weights_only=False)
    assert "optimizer" not in ckpt and ckpt["policy_config"]["kind"] == "modular"
    assert sum(p.stat().st_size for p in tiny_pretrained.rglob("*") if p.is_file()) < 2_000_000
    text = (tiny_pretrained / "README.md").read_text()
    assert "centipede-4" in text and "locomotion-frozen" in text and "memo imitate" in text
    assert "return of this policy on its own robot: " in text and "not measured" not in text


def test_export_refuses_non_modular_and_clobbering(tiny_pretrained, tmp_path):
    r = run("export-pretrained", tiny_pretrained.parent.parent / "run/expert", "--out", tmp_path / "x")
    assert r.exit_code == 1 and "modular" in r.output
    r = run("export-pretrained", tiny_pretrained.parent.parent / "run", "--out", tiny_pretrained)
    assert r.exit_code == 1 and "--force" in r.output


def test_transfer_from_pretrained_dir(tiny_pretrained, tmp_path):
    r = run(
        "transfer", "--from", tiny_pretrained, "--to", C12, "--steps", 512, "--out", tmp_path / "t", *TINY
    )
    assert r.exit_code == 0, r.output
    assert (tmp_path / "t/checkpoints/latest.pt").is_file()


def test_demo_writes_curves_table_and_resumes(tiny_pretrained, tmp_path):
    out = tmp_path / "demo"
    args = ["demo", "--from", tiny_pretrained, "--to", C6, "--out", out, *TINY]
    r = run(*args, "--steps", 512)
    assert r.exit_code == 0, r.output
    assert "memo" in r.output and "rl-mlp" in r.output and "steps to reach" in r.output
    assert {p.name for p in out.iterdir()} >= {"curves.png", "curves.csv", "REPORT.md", "memo", "rl-mlp"}
    assert report.read_curve(out / "memo/metrics.csv")[0][-1] == 512
    assert run(*args, "--steps", 512).exit_code == 1  # no clobbering
    r = run(*args, "--steps", 1024, "--resume")
    assert r.exit_code == 0, r.output
    for method in ("memo", "rl-mlp"):
        steps, _ = report.read_curve(out / method / "metrics.csv")
        assert steps[-1] == 1024 and len(steps) == len(set(steps))  # continued, nothing repeated


def test_demo_without_pretrained_says_how_to_make_it(tmp_path):
    r = run("demo", "--from", tmp_path / "missing", "--out", tmp_path / "demo")
    assert r.exit_code == 1
    assert "memo pretrain" in r.output and "memo export-pretrained" in r.output


SHIPPED = {  # each shipped pretrained run, and an edited robot it must transfer to
    "centipede-6": ("robots/centipede-12.yaml", "locomotion-frozen"),
    "worm-6": ("robots/worm-10.yaml", "locomotion-frozen"),
    "hybrid-6": ("robots/hybrid-10.yaml", "locomotion-frozen"),
    "claw-4": ("robots/claw-5.yaml", "grasp-cube"),
}


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_shipped_pretrained_runs_transfer(name, tmp_path):
    robot, task = SHIPPED[name]
    src = ROOT / "pretrained" / name
    r = run(
        "transfer",
        "--from",
        src,
        "--to",
        ROOT / robot,
        "--task",
        task,
        "--steps",
        256,
        "--out",
        tmp_path / "t",
        *TINY,
    )
    assert r.exit_code == 0, r.output
    assert (tmp_path / "t/checkpoints/latest.pt").is_file()


def test_a_demo_that_fails_on_its_input_leaves_no_folder(tmp_path):
    out = tmp_path / "demo"
    for args, message in [
        (["--to", tmp_path / "missing.yaml"], "no robot file"),
        (["--task", "swim"], "unknown task"),
    ]:
        r = run("demo", "--from", ROOT / "pretrained/centipede-6", "--out", out, *args)
        assert r.exit_code != 0 and message in r.output, r.output
        assert not out.exists()


def test_readme_commands_are_portable_when_the_runs_lived_elsewhere(tmp_path, monkeypatch):
    """An experiment's runs and robots lie in absolute paths of another checkout: the README's
    commands name robots/..., experiments/... and runs/<name>/<role> instead."""
    from memo.pretrained import made_by

    monkeypatch.chdir(tmp_path)
    ppo = {"total_steps": 10, "num_envs": 1, "num_steps": 10, "minibatches": 1, "epochs": 1, "lr": 3e-4}
    config = {
        "stage": "train", "robot": "/elsewhere/checkout/robots/imported/swimmer-6", "policy": "modular",
        "task": "/elsewhere/checkout/experiments/tasks/swim.yaml", "ppo": ppo, "seed": 0,
        "net": {"master_dim": 128}, "env_options": {"local_frame": "module"},
    }  # fmt: skip
    (line,) = made_by(config, Path("/elsewhere/runs/pretrain/seed0/rl-modular"), "swimmer-6")
    assert line.startswith("memo train robots/imported/swimmer-6 --task experiments/tasks/swim.yaml ")
    assert line.endswith("--out runs/swimmer-6/modular") and "/elsewhere" not in line
    config["task"] = "locomotion-frozen"
    assert "--task locomotion-frozen " in made_by(config, tmp_path / "run", "x")[0]
    # the matrix's runs, committed in experiments/runs, keep their place in the repository
    (line,) = made_by(config, Path("/other/checkout/experiments/runs/x/cpu/pretrain/seed0/rl-modular"), "x")
    assert line.endswith("--out experiments/runs/x/cpu/pretrain/seed0/rl-modular")


def test_export_of_moved_runs_still_names_the_expert(tiny_pretrained, tmp_path):
    """The runs moved (as the experiment matrix's did, into experiments/runs): the imitation's
    config names an expert folder that is gone, and the README still gives the expert's budget
    and command, read from the experiment layout's sibling expert; a sibling expert of another
    seed is not taken for it."""
    import shutil

    import yaml

    moved = tmp_path / "moved"
    shutil.copytree(tiny_pretrained.parent.parent / "run", moved)
    config = yaml.safe_load((moved / "memo/config.yaml").read_text())
    assert not Path(config["expert"]).is_relative_to(moved)  # still names the old place
    config["expert"] = str(tmp_path / "gone/expert")
    (moved / "memo/config.yaml").write_text(yaml.safe_dump(config))
    r = run("export-pretrained", moved / "memo", "--out", tmp_path / "x", "--episodes", "0")
    assert r.exit_code == 0, r.output
    text = (tmp_path / "x/README.md").read_text()
    assert "expert 2,048 PPO steps" in text and "memo train robots/centipede-4.yaml" in text
    trained = text.split("memo train ")[1].split("--out ")[1].split()[0]
    assert f"--expert {trained} " in text  # the expert the commands train, not the gone one

    expert = yaml.safe_load((moved / "expert/config.yaml").read_text())
    (moved / "expert/config.yaml").write_text(yaml.safe_dump({**expert, "seed": 1}))
    r = run("export-pretrained", moved / "memo", "--out", tmp_path / "y", "--episodes", "0")
    assert r.exit_code == 0, r.output
    text = (tmp_path / "y/README.md").read_text()
    assert "expert unknown PPO steps" in text and "memo train" not in text
