"""The morphogen CLI end to end on the shipped robots (typer's CliRunner, in process)."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from morphogen.cli import app

ROBOTS = Path(__file__).resolve().parents[2] / "robots"
runner = CliRunner()


def test_build_several_robots_prints_a_summary_and_writes_each(tmp_path):
    files = [str(ROBOTS / f"{name}.yaml") for name in ("centipede-6", "worm-6", "claw-3")]
    result = runner.invoke(app, ["build", *files, "--out", str(tmp_path), "--urdf", "--mesh"])
    assert result.exit_code == 0, result.output
    assert "leg x6, segment x2" in result.stdout and "arm x1, finger x3" in result.stdout
    for name in ("centipede-6", "worm-6", "claw-3"):
        folder = tmp_path / name
        assert {"robot.xml", "scene.xml", "partition.json", "spec.yaml", "robot.urdf", "robot.glb"} <= {
            p.name for p in folder.iterdir()
        }
        assert json.loads((folder / "partition.json").read_text())["robot"] == name


def test_build_with_render_writes_a_png(tmp_path):
    result = runner.invoke(app, ["build", str(ROBOTS / "worm-6.yaml"), "--out", str(tmp_path), "--render"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "worm-6" / "robot.png").stat().st_size > 1000


def test_validate_reports_all_problems_of_all_files(tmp_path):
    (tmp_path / "a.yaml").write_text("name: a\nkind: worm\nsegments: 1\n")
    (tmp_path / "b.yaml").write_text("name: b\nkind: claw\nfingers: 0\nlegs: 2\n")
    result = runner.invoke(
        app, ["validate", str(ROBOTS / "worm-6.yaml"), str(tmp_path / "a.yaml"), str(tmp_path / "b.yaml")]
    )
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 3
    assert any("a.yaml: segments:" in line for line in lines)
    assert any("b.yaml: fingers:" in line for line in lines) and any(
        "b.yaml: legs:" in line for line in lines
    )
    assert "ok  " in result.stdout


def test_validate_passes_every_shipped_robot():
    result = runner.invoke(app, ["validate", *map(str, sorted(ROBOTS.glob("*.yaml")))])
    assert result.exit_code == 0, result.output


def test_diff_says_which_types_transfer():
    result = runner.invoke(app, ["diff", str(ROBOTS / "centipede-6.yaml"), str(ROBOTS / "worm-6.yaml")])
    assert result.exit_code == 0, result.output
    assert "yes (same joint slots)" in result.stdout  # segment
    assert "only in centipede-6" in result.stdout  # leg
    assert "kind: 'centipede' -> 'worm'" in result.stdout


def test_diff_names_a_trees_modules_in_one_line():
    result = runner.invoke(app, ["diff", str(ROBOTS / "centipede-6.yaml"), str(ROBOTS / "quadruped.yaml")])
    assert result.exit_code == 0, result.output
    assert "modules: (not in centipede-6) -> [2 entries: front_left_leg, back_left_leg]" in result.stdout
    assert "'links'" not in result.stdout  # not the whole module spec


def test_diff_flags_a_type_whose_slots_differ(tmp_path):
    (tmp_path / "one.yaml").write_text(
        "extends: %s\nname: one\nleg: {links: [{name: a, joints: [{name: hip}]}]}\n"
        % (ROBOTS / "centipede-6.yaml")
    )
    result = runner.invoke(
        app, ["diff", str(ROBOTS / "centipede-6.yaml"), str(tmp_path / "one.yaml"), "--allow-outside"]
    )
    assert result.exit_code == 0, result.output
    assert "no: slots" in result.stdout


def test_view_without_display_says_so(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    result = runner.invoke(app, ["view", str(ROBOTS / "claw-4.yaml")])
    assert result.exit_code == 1 and "no display" in result.stderr


def test_summary_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(app, ["summary", str(ROBOTS / "hybrid-6.yaml")])
    assert result.exit_code == 0 and "segment x5, leg x6" in result.stdout
    assert list(tmp_path.iterdir()) == []
