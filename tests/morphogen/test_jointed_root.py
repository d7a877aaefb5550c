"""Locomotion on robots whose root moves on joints of its own (slides and a hinge, like
dm_control's planar swimmer and cheetah), imported with `morphogen import`: the global
observation's velocities are MuJoCo's own, and roots the task cannot describe are refused."""

import importlib.util
from pathlib import Path
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest
from dm_control import suite

from morphogen.envs import make_env
from morphogen.importer import import_robot
from morphogen.tasks.locomotion import Locomotion

SUITE = Path(suite.__file__).parent
ROBOTS = Path(__file__).resolve().parents[2] / "robots"


def _swimmer(tmp_path: Path, links: int = 6) -> Path:
    xml, assets = suite.swimmer.get_model_and_assets(links)
    for name, data in assets.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_bytes(data)
    (tmp_path / "swimmer.xml").write_bytes(xml)
    return tmp_path / "swimmer.xml"


def _one_env_arrays(model: mujoco.MjModel, data: mujoco.MjData) -> SimpleNamespace:
    return SimpleNamespace(
        xpos=data.xpos[None].copy(), xmat=data.xmat.reshape(1, -1, 9).copy(), qvel=data.qvel[None].copy()
    )


@pytest.mark.parametrize("source", ["swimmer", "cheetah"])
def test_jointed_root_velocities_are_mujocos_own(source, tmp_path):
    path = _swimmer(tmp_path) if source == "swimmer" else SUITE / "cheetah.xml"
    robot = import_robot(path, forward="-y" if source == "swimmer" else "x")
    env = make_env(robot, task="locomotion-frozen", num_envs=2, seed=0)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(30):
        env.step(rng.uniform(-1, 1, (2, env.act_dim)))
    model, task = env.model, env.task
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = env.sim.qpos[0], env.sim.qvel[0]
    mujoco.mj_forward(model, data)
    out = np.empty((1, Locomotion.global_dim))
    task.global_obs(_one_env_arrays(model, data), out)

    root = task.root
    rotation = data.xmat[root].reshape(3, 3)
    velocity = np.zeros(6)  # [angular; linear] of the root body's origin, world frame
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_XBODY, root, velocity, 0)
    omega = velocity[:3]
    hinge = [j for j in range(model.body_jntadr[root], model.body_jntadr[root] + model.body_jntnum[root])
             if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE][0]  # fmt: skip
    anchor_velocity = velocity[3:] - np.cross(omega, data.xpos[root] - data.xanchor[hinge])
    assert np.abs(omega).max() > 1e-3 and np.abs(anchor_velocity).max() > 1e-3  # it moved
    np.testing.assert_allclose(out[0, :9], data.xmat[root], atol=1e-12)
    np.testing.assert_allclose(out[0, 9:12], rotation.T @ anchor_velocity, atol=1e-9)
    np.testing.assert_allclose(out[0, 12:15], rotation.T @ omega, atol=1e-9)
    assert out[0, 15] == pytest.approx(data.xpos[root, 2])


def test_swimmer_forward_minus_y_faces_world_x(tmp_path):
    robot = import_robot(_swimmer(tmp_path), forward="-y")
    model = robot.model
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    nose, tail = data.geom("nose").xpos, data.xpos[model.nbody - 1]
    assert nose[0] > tail[0] + 0.2 and abs(nose[1] - tail[1]) < 1e-6  # the body lies along x, nose first


def _root_joints_case(tmp_path: Path, joints: str) -> Path:
    xml = f"""<mujoco><worldbody><body name="root" pos="0 0 0.2">{joints}
      <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02"/>
      <body name="tail" pos="0.2 0 0"><joint name="bend" axis="0 0 1"/><geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02"/></body>
    </body></worldbody><actuator><motor joint="bend"/></actuator></mujoco>"""
    (tmp_path / "robot.xml").write_text(xml)
    return tmp_path / "robot.xml"


@pytest.mark.parametrize(
    "joints, message",
    [
        ("", "has no joint"),
        ('<joint name="r" type="ball"/>', "mjJNT_BALL joint"),
        ('<joint name="h" axis="0 0 1"/><joint name="s" type="slide" axis="1 0 0"/>', "comes after a hinge"),
        ('<joint name="h1" axis="0 0 1"/><joint name="h2" axis="0 1 0"/>', "more than one hinge"),
    ],
    ids=["fixed", "ball", "slide-after-hinge", "two-hinges"],
)
def test_roots_the_task_cannot_describe_are_refused_by_name(joints, message, tmp_path):
    robot = import_robot(_root_joints_case(tmp_path, joints))
    with pytest.raises(ValueError, match=message) as err:
        make_env(robot, task="locomotion-frozen", num_envs=1, seed=0)
    assert "'root'" in str(err.value)


def test_shipped_swimmers_are_the_generator_imported(tmp_path):
    """robots/imported/swimmer-{6,12} are what make_swimmers.py writes from the installed dm_control."""
    spec = importlib.util.spec_from_file_location("make_swimmers", ROBOTS / "imported" / "make_swimmers.py")
    make_swimmers = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make_swimmers)
    for links, modules in ((6, 5), (12, 11)):
        shipped = ROBOTS / "imported" / f"swimmer-{links}"
        (tmp_path / str(links)).mkdir()
        fresh = import_robot(make_swimmers.write_swimmer_source(links, tmp_path / str(links)), forward="-y")
        assert fresh.name == f"swimmer-{links}"
        assert len(fresh.partition.modules) == modules
        assert {m.type for m in fresh.partition.modules} == {"segment"}
        assert (shipped / "partition.json").read_text() == fresh.partition.to_json()
