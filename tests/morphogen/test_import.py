"""`morphogen import`: existing MJCF / URDF robots partitioned automatically (morphogen/importer)."""

from __future__ import annotations

import json
from pathlib import Path

import dm_control
import mujoco
import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

import morphogen
from morphogen.cli import app
from morphogen.errors import MorphogenError
from morphogen.importer import import_robot, write_imported
from morphogen.partition import Partition

SUITE = Path(dm_control.__file__).parent / "suite"
ROBOTS = Path(__file__).resolve().parents[2] / "robots"
runner = CliRunner()
pytestmark = pytest.mark.filterwarnings("ignore:compiler attribute 'settotalmass':UserWarning")


def _types(partition: Partition) -> set[frozenset[frozenset[str]]]:
    """The type grouping, names aside: a set of types, each a set of modules' joint sets."""
    return {frozenset(frozenset(m.joints) for m in partition.modules_of_type(t)) for t in partition.types}


# -- (a) dm_control's models -------------------------------------------------------------------
def test_quadruped_legs_are_one_type_with_the_same_slots():
    robot = import_robot(SUITE / "quadruped.xml")
    p = robot.partition
    assert p.root_body == "torso" and len(p.modules) == 4 and len(p.types) == 1
    (slots,) = p.types.values()
    assert all(tuple(j.rsplit("/", 1)[-1] for j in m.joints) == slots for m in p.modules)
    # One module per leg: each holds the joints of one hip_* subtree (dm_control drives the yaw
    # joints directly, pitch/knee/ankle only through tendon actuators: not in the partition).
    assert sorted(m.bodies[0] for m in p.modules) == sorted(
        f"hip_{a}_{b}" for a in ("front", "back") for b in ("left", "right")
    )
    assert "lift_front_left" in robot.explanation and "not in the partition" in robot.explanation
    # The scenery (floor, walls, ball) is gone; the home key stands the robot on the floor.
    names = {robot.model.body(b).name for b in range(robot.model.nbody)}
    assert (
        "ball" not in names
        and robot.model.ngeom < mujoco.MjModel.from_xml_path(str(SUITE / "quadruped.xml")).ngeom
    )
    assert robot.model.key("home").qpos[2] == pytest.approx(0.53, abs=0.01)


def test_cheetah_front_and_back_legs_are_different_types():
    robot = import_robot(SUITE / "cheetah.xml")
    p = robot.partition
    assert len(p.modules) == 2 and len(p.types) == 2
    assert {m.joints for m in p.modules} == {("bthigh", "bshin", "bfoot"), ("fthigh", "fshin", "ffoot")}
    assert "fthigh: not type bthigh (bthigh): masses: body 0" in robot.explanation


def test_walker_legs_are_one_type():
    p = import_robot(SUITE / "walker.xml").partition
    assert p.types == {"thigh": ("hip", "knee", "ankle")}
    assert {frozenset(m.actuators) for m in p.modules} == {
        frozenset({"right_hip", "right_knee", "right_ankle"}),
        frozenset({"left_hip", "left_knee", "left_ankle"}),
    }
    assert [m.kind for m in p.modules] == ["limb", "limb"]


def test_humanoid_arms_mirror_and_the_asymmetric_legs_are_told_apart():
    robot = import_robot(SUITE / "humanoid.xml")
    arms = robot.partition.modules_of_type("upper_arm")
    assert {m.name for m in arms} == {"right_upper_arm", "left_upper_arm"}
    assert (
        "left_upper_arm: type upper_arm, same as right_upper_arm (mirror image (y -> -y))"
        in robot.explanation
    )
    # dm_control's left and right hip_y ranges differ (-150..20 vs -120..20 degrees).
    assert "left_thigh: not type right_thigh (right_thigh): ranges: slot 2" in robot.explanation


def test_a_model_without_actuators_is_refused():
    with pytest.raises(MorphogenError, match="no actuators, so nothing to control"):
        import_robot(SUITE / "swimmer.xml")


CLASHING = """<mujoco model="clash">
  <asset>
    <texture name="grid" type="2d" builtin="checker" width="32" height="32" rgb1="1 0 0" rgb2="0 1 0"/>
    <material name="grid" texture="grid"/>
  </asset>
  <worldbody>
    <geom name="ground" type="plane" size="5 5 .1"/>
    <site name="target" pos="1 0 0"/>
    <body name="base" pos="0 0 0.5">
      <freejoint/>
      <geom name="floor" type="box" size=".2 .2 .05" material="grid"/>
      <site name="imu"/>
      <body name="arm1" pos=".2 0 0"><joint name="a1" axis="0 1 0" range="-1 1"/>
        <geom type="capsule" fromto="0 0 0 .2 0 0" size=".02"/>
        <body pos=".2 0 0"><joint name="a2" axis="0 1 0" range="-1 1"/>
          <geom type="capsule" fromto="0 0 0 .2 0 0" size=".02"/></body></body>
      <body name="arm2" pos="-.2 0 0" euler="0 0 180"><joint name="b1" axis="0 1 0" range="-1 1"/>
        <geom type="capsule" fromto="0 0 0 .2 0 0" size=".02"/>
        <body pos=".2 0 0"><joint name="b2" axis="0 1 0" range="-1 1"/>
          <geom type="capsule" fromto="0 0 0 .2 0 0" size=".02"/></body></body>
    </body>
  </worldbody>
  <contact><pair geom1="floor" geom2="ground"/></contact>
  <actuator><motor joint="a1"/><motor joint="b1"/><motor joint="a2"/><motor joint="b2"/></actuator>
  <sensor><framepos objtype="site" objname="imu" reftype="site" refname="target"/><jointpos joint="a1"/></sensor>
</mujoco>
"""


def test_scenery_references_unnamed_elements_and_scene_name_clashes(tmp_path):
    (tmp_path / "clash.xml").write_text(CLASHING)
    robot = import_robot(tmp_path / "clash.xml")
    m = robot.model
    # The sensor and pair that refer to the world's site and plane go with them.
    assert m.nsensor == 1 and m.npair == 0 and "sensor (unnamed), contact pair (unnamed)" in robot.explanation
    # Named like the scene's own elements: renamed, so the scene loads.
    assert {m.material(i).name for i in range(m.nmat)} == {"robot_grid"} and m.geom("robot_floor")
    write_imported(robot, tmp_path / "out")
    assert mujoco.MjModel.from_xml_path(str(tmp_path / "out" / "scene.xml")).nsensor == 1
    # Unnamed bodies and joints got names; the arms (one turned half a turn in the file, alike
    # in their own frames) are one type; no shared name tokens: slots slot0, slot1, joints renamed.
    assert robot.partition.types == {"arm": ("slot0", "slot1")}
    assert robot.partition.modules[0].joints == ("arm1/slot0", "arm1/slot1")
    assert robot.partition.modules[0].bodies == ("arm1", "body0")
    assert m.sensor_objid[0] == m.joint("arm1/slot0").id  # the jointpos sensor follows the rename


# -- (b) round trip through a built robot ------------------------------------------------------
def test_round_trip_of_a_built_centipede(tmp_path):
    built = morphogen.build_file(ROBOTS / "centipede-6.yaml")
    (tmp_path / "robot.xml").write_text(built.xml)
    p = import_robot(tmp_path / "robot.xml").partition
    assert {frozenset(m.joints) for m in p.modules} == {frozenset(m.joints) for m in built.partition.modules}
    assert _types(p) == _types(built.partition)
    assert p.root_body == built.partition.root_body and p.joints == built.partition.joints
    kinds = {m.name: m.kind for m in p.modules}
    assert kinds["seg1"] == "body" and kinds["seg1/left_leg"] == "limb"
    # The names already end in their slots: nothing renamed, the slots are the builder's.
    assert sorted(p.types.values()) == sorted(built.partition.types.values())


# -- (c) --partition FILE ----------------------------------------------------------------------
def _walker_yaml(tmp_path: Path) -> dict:
    robot = import_robot(SUITE / "walker.xml")
    return yaml.safe_load(robot.partition_yaml)


def test_a_user_partition_replaces_the_automatic_one(tmp_path):
    data = _walker_yaml(tmp_path)
    data["modules"][0]["type"], data["modules"][1]["type"] = "right_leg", "left_leg"
    data["modules"][1]["slots"] = ["h", "k", "a"]
    path = tmp_path / "partition.yaml"
    path.write_text(yaml.safe_dump(data))
    p = import_robot(SUITE / "walker.xml", partition_file=path).partition
    assert p.types == {"right_leg": ("hip", "knee", "ankle"), "left_leg": ("h", "k", "a")}
    assert p.modules[1].joints == ("left_thigh/h", "left_thigh/k", "left_thigh/a")
    assert {m.kind for m in p.modules} == {"limb"}


def test_the_written_partition_yaml_read_back_gives_the_same_partition(tmp_path):
    robot = import_robot(SUITE / "humanoid.xml")
    (tmp_path / "p.yaml").write_text(robot.partition_yaml)
    again = import_robot(SUITE / "humanoid.xml", partition_file=tmp_path / "p.yaml")
    assert again.partition.matches(robot.partition)


@pytest.mark.parametrize(
    ("edit", "field", "message"),
    [
        (
            lambda d: d["modules"][1]["joints"].__setitem__(0, "right_hip"),
            "modules.1.joints",
            "in two modules",
        ),
        (
            lambda d: d["modules"][1].__setitem__("slots", ["hip", "ankle", "knee"]),
            "modules.1.slots",
            "differ from the slots of type 'thigh'",
        ),
        (
            lambda d: (d["modules"][1]["joints"].pop(), d["modules"][1].pop("slots")),
            "modules.1.joints",
            "2 joints, but type 'thigh' has 3 slots",
        ),
        (lambda d: d["modules"][0]["joints"].append("rootx"), "modules.0.joints", "no actuator of its own"),
        (lambda d: d["modules"][0].__setitem__("colour", "red"), "modules.0.colour", "unknown field"),
    ],
)
def test_a_wrong_user_partition_is_refused_naming_file_and_field(tmp_path, edit, field, message):
    data = _walker_yaml(tmp_path)
    edit(data)
    path = tmp_path / "partition.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(MorphogenError) as info:
        import_robot(SUITE / "walker.xml", partition_file=path)
    assert any(
        p.file == str(path) and p.field == field and message in p.message for p in info.value.problems
    ), [str(p) for p in info.value.problems]


# -- (d) URDF ----------------------------------------------------------------------------------
def _link(name: str, mass: float, length: float) -> str:
    inertia = '<inertia ixx="0.002" iyy="0.002" izz="0.0005" ixy="0" ixz="0" iyz="0"/>'
    shape = (
        f'<origin xyz="0 0 {-length / 2}"/><geometry><cylinder radius="0.03" length="{length}"/></geometry>'
    )
    return (
        f'<link name="{name}"><inertial><origin xyz="0 0 {-length / 2}"/><mass value="{mass}"/>{inertia}'
        f"</inertial><collision>{shape}</collision></link>\n"
    )


def _joint(name: str, parent: str, child: str, xyz: str, axis: str, lo: float, hi: float) -> str:
    return (
        f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}"/><axis xyz="{axis}"/><limit lower="{lo}" upper="{hi}" effort="30" velocity="5"/></joint>\n'
    )


def write_biped_urdf(path: Path) -> Path:
    """Two legs mirrored in y: hip roll (axis x, ranges mirrored), hip pitch, knee; fixed feet."""
    parts = [
        '<?xml version="1.0"?>\n<robot name="biped">\n<link name="pelvis"><inertial><mass value="3"/>'
        '<inertia ixx="0.03" iyy="0.03" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial>'
        '<collision><geometry><box size="0.2 0.3 0.1"/></geometry></collision></link>\n'
    ]
    for side, s in (("left", 1), ("right", -1)):
        roll = (-0.2, 0.5) if s > 0 else (-0.5, 0.2)
        parts += [
            _link(f"{side}_hip", 0.3, 0.05),
            _link(f"{side}_thigh", 1.0, 0.3),
            _link(f"{side}_shin", 0.8, 0.3),
            f'<link name="{side}_foot"><inertial><mass value="0.2"/><inertia ixx="0.0002" iyy="0.0002" '
            'izz="0.0002" ixy="0" ixz="0" iyz="0"/></inertial><collision><geometry><box size="0.12 0.06 0.02"/>'
            "</geometry></collision></link>\n",
            _joint(f"{side}_hip_roll", "pelvis", f"{side}_hip", f"0 {s * 0.1} -0.05", "1 0 0", *roll),
            _joint(f"{side}_hip_pitch", f"{side}_hip", f"{side}_thigh", "0 0 -0.05", "0 1 0", -1, 1),
            _joint(f"{side}_knee", f"{side}_thigh", f"{side}_shin", "0 0 -0.3", "0 1 0", 0, 2),
            f'<joint name="{side}_ankle" type="fixed"><parent link="{side}_shin"/><child link="{side}_foot"/>'
            '<origin xyz="0.03 0 -0.31"/></joint>\n',
        ]
    path.write_text("".join(parts) + "</robot>\n")
    return path


def test_a_urdf_biped_imports_with_mirrored_legs_of_one_type(tmp_path):
    robot = import_robot(write_biped_urdf(tmp_path / "biped.urdf"))
    p, model = robot.partition, robot.model
    assert p.robot == "biped" and p.root_body == "pelvis"
    assert p.types == {"hip": ("hip_roll", "hip_pitch", "knee")}
    assert "right_hip: type hip, same as left_hip (mirror image (y -> -y))" in robot.explanation
    # No link 'world' holds the pelvis: it floats. Every joint got a motor, ctrlrange = effort.
    assert model.jnt_type[model.body("pelvis").jntadr[0]] == mujoco.mjtJoint.mjJNT_FREE
    assert model.nu == 6 and np.allclose(model.actuator_ctrlrange, [[-30, 30]] * 6)
    write_imported(robot, tmp_path / "out")
    assert mujoco.MjModel.from_xml_path(str(tmp_path / "out" / "scene.xml")).nu == 6


def test_forward_y_turns_the_robot_onto_x(tmp_path):
    urdf = write_biped_urdf(tmp_path / "biped.urdf")
    plain, turned = import_robot(urdf), import_robot(urdf, forward="y")
    for robot, expected in ((plain, [0, 0.1]), (turned, [0.1, 0])):
        data = mujoco.MjData(robot.model)
        mujoco.mj_kinematics(robot.model, data)
        assert np.allclose(data.xpos[robot.model.body("left_hip").id, :2], expected, atol=1e-9)
    assert turned.partition.types == plain.partition.types


# -- (e) the CLI -------------------------------------------------------------------------------
def test_cli_writes_the_files_and_explains(tmp_path):
    out = tmp_path / "walker"
    result = runner.invoke(app, ["import", str(SUITE / "walker.xml"), "--out", str(out), "--explain"])
    assert result.exit_code == 0, result.output
    assert {p.name for p in out.iterdir()} == {"robot.xml", "scene.xml", "partition.json", "partition.yaml"}
    assert (
        "modules (2, automatic):" in result.stdout
        and "left_thigh: type thigh, same as right_thigh" in result.stdout
    )
    written = Partition.load(out / "partition.json")
    written.check_against(mujoco.MjModel.from_xml_path(str(out / "robot.xml")))
    assert json.loads((out / "partition.json").read_text())["types"] == {
        "thigh": {"slots": ["hip", "knee", "ankle"]}
    }
    # partition.yaml goes back in as --partition and gives the same partition.
    again = tmp_path / "again"
    result = runner.invoke(
        app,
        [
            "import",
            str(SUITE / "walker.xml"),
            "--out",
            str(again),
            "--partition",
            str(out / "partition.yaml"),
        ],
    )
    assert result.exit_code == 0, result.output
    assert Partition.load(again / "partition.json").matches(written)


def test_cli_failing_import_leaves_no_dir(tmp_path):
    out = tmp_path / "nested" / "swimmer"
    result = runner.invoke(app, ["import", str(SUITE / "swimmer.xml"), "--out", str(out)])
    assert result.exit_code == 2
    assert f"{SUITE / 'swimmer.xml'}: the model has no actuators" in result.stderr
    assert not out.exists() and not (tmp_path / "nested").exists()
    bad = tmp_path / "partition.yaml"
    bad.write_text("modules: [{name: a, type: t, joints: [nope]}]\n")
    result = runner.invoke(
        app, ["import", str(SUITE / "walker.xml"), "--out", str(out), "--partition", str(bad)]
    )
    assert result.exit_code == 2 and f"{bad}: modules.0.joints: no joint 'nope' in the model" in result.stderr
    assert not out.exists()


# -- (5) the env -------------------------------------------------------------------------------
def test_an_imported_free_floating_robot_runs_the_locomotion_env():
    robot = import_robot(SUITE / "quadruped.xml")
    env = morphogen.make_env(robot, task="locomotion-flat", num_envs=2, nthread=1)
    obs = env.reset(seed=0)
    assert env.act_dim == 4 and obs.shape == (2, env.observation_structure.size)
    rng = np.random.default_rng(0)
    for _ in range(20):
        obs, reward, *_ = env.step(rng.uniform(-1, 1, (2, env.act_dim)))
    assert np.isfinite(obs).all() and np.isfinite(reward).all()
    assert [g.type for g in env.observation_structure.type_groups()] == ["hip"]


def test_a_planar_walker_runs_the_locomotion_env_on_its_root_joints():
    """dm_control's walker moves on rootz, rootx (slides) and rooty (a hinge): the task reads
    its velocities from those (tests/morphogen/test_jointed_root.py checks them)."""
    robot = import_robot(SUITE / "walker.xml")
    env = morphogen.make_env(robot, task="locomotion-flat", num_envs=1, nthread=1)
    dofs, linear, angular = env.task.root_axes
    assert linear[:2].tolist() == [[0, 0, 1], [1, 0, 0]] and angular[2].tolist() == [0, 1, 0]
    env.reset(seed=0)
    env.step(np.zeros((1, env.act_dim)))
