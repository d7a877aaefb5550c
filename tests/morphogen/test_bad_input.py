"""Each kind of bad input gives one clear problem naming file, field and cause, and writes nothing."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from morphogen import build_file
from morphogen.cli import app
from morphogen.errors import BuildError, MorphogenError, SpecError
from morphogen.output import write_robot

CASES = {
    "unknown_key": (
        {"bad.yaml": "name: bad\nkind: centipede\nsegmets: 4\n"},
        "bad.yaml",
        "segmets",
        ["unknown key", "did you mean 'segments'"],
    ),
    "wrong_type": (
        {"bad.yaml": "name: bad\nkind: centipede\nsegments: six\n"},
        "bad.yaml",
        "segments",
        ["valid integer", "'six'"],
    ),
    "out_of_range": (
        {"bad.yaml": "name: bad\nkind: centipede\nleg: {density: -1}\n"},
        "bad.yaml",
        "leg.density",
        ["greater than 0", "kg/m^3"],
    ),
    "missing_extends": (
        {"bad.yaml": "extends: nowhere.yaml\nname: bad\n"},
        "bad.yaml",
        "extends",
        ["'nowhere.yaml' not found"],
    ),
    "cyclic_extends": (
        {"bad.yaml": "extends: other.yaml\nname: bad\n", "other.yaml": "extends: bad.yaml\nname: o\n"},
        "other.yaml",
        "extends",
        ["cyclic extends", "bad.yaml -> other.yaml -> bad.yaml"],
    ),
    "claw_without_fingers": (
        {"bad.yaml": "name: bad\nkind: claw\nfingers: 0\n"},
        "bad.yaml",
        "fingers",
        ["greater than or equal to 1"],
    ),
    "type_differs_structurally": (
        {"bad.yaml": "name: bad\nkind: hybrid\nworm_segment: {joints: [{name: yaw}]}\n"},
        "bad.yaml",
        "worm_segment.joints",
        ["type 'segment'", "own `type:`"],
    ),
    "mujoco_refuses": (
        {
            "bad.yaml": "name: bad\nkind: centipede\nleg:\n  density: 0.001\n  links:\n"
            "    - {name: a, length: 0.0001, radius: 0.00001, joints: [{name: j}]}\n"
        },
        "bad.yaml",
        "leg.links.0",
        ["MuJoCo refused", "mass and inertia"],
    ),
    "inherited_bad_value": (
        {
            "bad.yaml": "extends: base.yaml\nname: bad\n",
            "base.yaml": "name: base\nkind: worm\nsegment: {gap: 9}\n",
        },
        "base.yaml",
        "segment.gap",
        ["less than or equal to 1"],
    ),
}


def _write(tmp_path: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    return tmp_path / "bad.yaml"


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_one_problem_naming_file_field_and_cause(case, tmp_path):
    files, file, field, phrases = CASES[case]
    with pytest.raises(MorphogenError) as caught:
        build_file(_write(tmp_path, files))
    assert len(caught.value.problems) == 1, caught.value.problems
    problem = caught.value.problems[0]
    assert Path(problem.file).name == file and problem.field == field
    for phrase in phrases:
        assert phrase in problem.message


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_cli_build_exits_2_one_line_per_problem_and_writes_nothing(case, tmp_path):
    files, file, field, _ = CASES[case]
    spec = _write(tmp_path, files)
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["build", str(spec), "--out", str(out)])
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and f"{file}: {field}: " in lines[0]
    assert not out.exists() or not any(out.iterdir())


def test_every_pydantic_problem_is_reported_at_once(tmp_path):
    spec = _write(
        tmp_path, {"bad.yaml": "name: bad\nkind: centipede\nsegments: 0\nbogus: 1\nleg: {density: x}\n"}
    )
    with pytest.raises(SpecError) as caught:
        build_file(spec)
    assert {p.field for p in caught.value.problems} == {"segments", "bogus", "leg.density"}


def test_a_different_robots_output_is_never_overwritten(tmp_path):
    robots = Path(__file__).resolve().parents[2] / "robots"
    write_robot(build_file(robots / "claw-4.yaml"), tmp_path)
    (tmp_path / "claw-3").mkdir()
    (tmp_path / "claw-3" / "partition.json").write_text((tmp_path / "claw-4" / "partition.json").read_text())
    with pytest.raises(BuildError, match="holds robot 'claw-4'"):
        write_robot(build_file(robots / "claw-3.yaml"), tmp_path)
    assert sorted(p.name for p in (tmp_path / "claw-3").iterdir()) == ["partition.json"]


def test_a_folder_that_is_not_a_morphogen_output_is_never_overwritten(tmp_path):
    robots = Path(__file__).resolve().parents[2] / "robots"
    (tmp_path / "claw-4").mkdir()
    (tmp_path / "claw-4" / "notes.txt").write_text("mine")
    result = CliRunner().invoke(app, ["build", str(robots / "claw-4.yaml"), "--out", str(tmp_path)])
    assert result.exit_code == 2 and "not a morphogen output" in result.stderr
    assert (tmp_path / "claw-4" / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["claw-4"], "no staging folder left"


def test_a_design_that_simulates_unstably_is_refused(tmp_path):
    spec = _write(
        tmp_path,
        {
            "bad.yaml": (
                "name: bad\nkind: centipede\nphysics: {timestep: 0.05}\nleg:\n  density: 1\n  links:\n"
                "    - {name: a, length: 0.01, radius: 0.002, joints: [{name: j, gear: 5000, damping: 0, armature: 0}]}\n"
            )
        },
    )
    result = CliRunner().invoke(app, ["validate", str(spec)])
    assert result.exit_code == 2 and "unstable in simulation" in result.stderr
