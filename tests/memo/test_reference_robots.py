"""The MeMo paper's locomotion robots in the reference code's layout (robots/reference/, made by
robots/reference/make_reference_robots.py; docs/MEMO.md, "The robots' module layouts"): their
joint and module counts are the reference's, the shipped folders are what the script writes, and
the modules of the 6-legged designs transfer to the 10- and 12-legged ones type for type."""

import importlib.util
from pathlib import Path

import pytest
from typer.testing import CliRunner

from memo.cli import app
from memo.envs import load_robot, make_env

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "robots" / "reference"
# joints and modules of each robot in the reference code (its rule sequences and rank_*.json)
LAYOUT = {
    "ref-centipede-6": (34, 8), "ref-centipede-12": (70, 17), "ref-worm-6": (18, 3),
    "ref-worm-10": (32, 5), "ref-hybrid-6": (30, 7), "ref-hybrid-10": (47, 11),
}  # fmt: skip
TYPES = {"centipede": {"body2", "leg5"}, "worm": {"head", "worm_unit"}, "hybrid": {"head", "body3", "leg5"}}
TINY = ["--num-envs", "2", "--num-steps", "32", "--minibatches", "2", "--epochs", "1", "--quiet"]


def _script():
    spec = importlib.util.spec_from_file_location(
        "make_reference_robots", REFERENCE / "make_reference_robots.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("name", sorted(LAYOUT))
def test_each_robot_has_the_reference_layout(name):
    robot = load_robot(REFERENCE / name)
    joints, modules = LAYOUT[name]
    assert len(robot.partition.joints) == joints and len(robot.partition.modules) == modules
    assert {m.type for m in robot.partition.modules} == TYPES[name.split("-")[1]]
    env = make_env(robot, "locomotion-frozen", 1, 0)
    assert env.obs_dim == 16 + 14 * joints  # the reference's observation size, 16 + 14 per joint


def test_a_module_spans_several_segments_as_in_the_reference():
    part = load_robot(REFERENCE / "ref-worm-6").partition
    unit = next(m for m in part.modules if m.type == "worm_unit")
    assert set(unit.bodies) >= {"seg3", "seg4", "seg5"}  # three body joints
    assert len(unit.joints) == 7  # and the 2-hinge legs of the segment the third one moves


@pytest.mark.parametrize("name", ["ref-worm-6", "ref-hybrid-10"])
def test_the_shipped_folders_are_what_the_script_writes(name, tmp_path):
    folder = _script().make(name, tmp_path)
    for file in ("robot.xml", "partition.json", "partition.yaml", "scene.xml"):
        assert (folder / file).read_text() == (REFERENCE / name / file).read_text(), file
    for sub in ("trees", "partitions"):
        assert (tmp_path / sub / f"{name}.yaml").read_text() == (REFERENCE / sub / f"{name}.yaml").read_text()


def test_the_hybrids_modules_transfer_type_for_type(tmp_path):
    source, target = tmp_path / "hybrid-6", tmp_path / "hybrid-10"
    r = CliRunner().invoke(app, ["train", str(REFERENCE / "ref-hybrid-6"), "--policy", "modular",
                                 "--task", "locomotion-frozen", "--steps", "64", "--out", str(source), *TINY])  # fmt: skip
    assert r.exit_code == 0, r.output
    r = CliRunner().invoke(app, ["transfer", "--from", str(source), "--to", str(REFERENCE / "ref-hybrid-10"),
                                 "--task", "locomotion-frozen", "--steps", "64", "--out", str(target), *TINY])  # fmt: skip
    assert r.exit_code == 0, r.output  # no --train-missing: every type of the 10-legged robot is loaded
