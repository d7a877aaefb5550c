"""URDF, mesh and thumbnail exports, and the on-disk output folder."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest
import trimesh
import yourdfpy
from _robots_common import ROBOT_FILES, built, every_robot

from morphogen import load_robot
from morphogen.build import build_scene
from morphogen.export.mesh import write_mesh
from morphogen.export.render import render, write_png
from morphogen.export.urdf import write_urdf
from morphogen.output import Extras, write_robot

CLAW = next(p for p in ROBOT_FILES if p.stem == "claw-4")
CENTIPEDE = next(p for p in ROBOT_FILES if p.stem == "centipede-6")


@every_robot
def test_urdf_round_trips_with_same_joint_names_and_limits(path, tmp_path):
    robot = built(path)
    write_urdf(robot, tmp_path / "robot.urdf")
    urdf = yourdfpy.URDF.load(str(tmp_path / "robot.urdf"), load_meshes=False)
    assert urdf.validate(), urdf.errors
    assert set(urdf.actuated_joint_names) == set(robot.partition.joints)
    for name in robot.partition.joints:
        expected = robot.model.joint(name).range
        limit = urdf.joint_map[name].limit
        assert (limit.lower, limit.upper) == pytest.approx(tuple(expected))


@pytest.mark.parametrize("path", [CLAW, CENTIPEDE], ids=["claw-4", "centipede-6"])
def test_urdf_forward_kinematics_matches_mujoco(path, tmp_path):
    """Zero configuration: every URDF link frame sits on its MuJoCo body's (joint) frame."""
    robot = built(path)
    write_urdf(robot, tmp_path / "robot.urdf")
    urdf = yourdfpy.URDF.load(str(tmp_path / "robot.urdf"), load_meshes=False)
    model = robot.model
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    base = model.body(urdf.base_link).id if urdf.base_link != "world" else 0
    base_rot, base_pos = data.xmat[base].reshape(3, 3), data.xpos[base]
    for body in range(1, model.nbody):
        rot = data.xmat[body].reshape(3, 3)
        adr = model.body_jntadr[body]
        offset = (
            model.jnt_pos[adr]
            if adr >= 0 and model.jnt_type[adr] != mujoco.mjtJoint.mjJNT_FREE
            else np.zeros(3)
        )
        pos = base_rot.T @ (data.xpos[body] + rot @ offset - base_pos)
        link = urdf.get_transform(model.body(body).name, urdf.base_link)
        assert link[:3, 3] == pytest.approx(pos, abs=1e-9)
        assert link[:3, :3] == pytest.approx(base_rot.T @ rot, abs=1e-9)


@pytest.mark.parametrize("suffix", [".glb", ".stl"])
def test_mesh_export_is_a_valid_rest_pose_mesh(suffix, tmp_path):
    robot = built(CENTIPEDE)
    write_mesh(robot, tmp_path / f"robot{suffix}")
    mesh = trimesh.load(str(tmp_path / f"robot{suffix}"), force="mesh")
    assert len(mesh.faces) > 100
    low, high = mesh.bounds
    assert low[2] > 0, "the home pose stands above the floor"
    assert high[0] - low[0] > 0.5, "the body spans its three segments"


def test_png_thumbnail_is_a_non_blank_image(tmp_path):
    robot = built(CLAW)
    write_png(robot, tmp_path / "robot.png")
    assert (tmp_path / "robot.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = render(robot, width=64, height=48)
    assert image.shape == (48, 64, 3) and image.std() > 5


def test_output_folder_has_every_file_and_scene_compiles_from_disk(tmp_path):
    robot = built(CLAW)
    folder = write_robot(robot, tmp_path, Extras(urdf=True, mesh=True, render=True))
    assert folder == tmp_path / "claw-4"
    names = {p.name for p in folder.iterdir()}
    assert names == {
        "robot.xml",
        "scene.xml",
        "partition.json",
        "spec.yaml",
        "robot.urdf",
        "robot.glb",
        "robot.png",
    }
    scene = mujoco.MjModel.from_xml_path(str(folder / "scene.xml"))
    expected = build_scene(robot)
    assert (scene.nq, scene.nu, scene.nkey) == (expected.nq, expected.nu, expected.nkey)
    assert np.allclose(scene.key_qpos, expected.key_qpos)
    assert json.loads((folder / "partition.json").read_text())["robot"] == "claw-4"
    assert [p.name for p in tmp_path.iterdir()] == ["claw-4"], "no staging folder left behind"


def test_resolved_spec_loads_to_the_same_spec(tmp_path):
    robot = built(next(p for p in ROBOT_FILES if p.stem == "centipede-12"))
    folder = write_robot(robot, tmp_path)
    assert "extends:" not in (folder / "spec.yaml").read_text()
    assert load_robot(folder / "spec.yaml") == robot.spec


def test_rebuilding_the_same_robot_replaces_its_output(tmp_path):
    folder = write_robot(built(CLAW), tmp_path, Extras(render=False, urdf=True))
    write_robot(built(CLAW), tmp_path)
    assert not (folder / "robot.urdf").exists(), "the old output was replaced, not merged"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["claw-4"]
