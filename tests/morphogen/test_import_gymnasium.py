"""`morphogen import` on the MuJoCo models Gymnasium ships (gymnasium/envs/mujoco/assets): the
automatic partition covers every actuated joint once, repeated limbs share a type, and the
locomotion task runs on them, free roots (ant, humanoid) and planar ones (the rest) alike."""

import warnings
from pathlib import Path

import gymnasium
import mujoco
import numpy as np
import pytest

from morphogen.envs import make_env
from morphogen.importer import import_robot

ASSETS = Path(gymnasium.__file__).parent / "envs" / "mujoco" / "assets"

# model -> {type: count} the automatic partition must find (the repeated limbs)
EXPECTED_TYPES = {
    "ant": {"aux": 4},
    "walker2d": {"thigh": 2},
    "humanoid": {"thigh": 2, "upper_arm": 2, "lwaist": 1, "pelvis": 1},
    "half_cheetah": {"bthigh": 1, "fthigh": 1},
    "hopper": {"thigh": 1},
    "swimmer": {"mid": 1},
}


@pytest.mark.parametrize("name", sorted(EXPECTED_TYPES))
def test_gymnasium_models_partition_every_actuated_joint_once(name):
    robot = import_robot(ASSETS / f"{name}.xml")
    source = mujoco.MjModel.from_xml_path(str(ASSETS / f"{name}.xml"))
    actuated = {source.joint(source.actuator_trnid[a, 0]).name for a in range(source.nu)}
    joints = [j for m in robot.partition.modules for j in m.joints]
    assert len(joints) == len(set(joints)) == len(actuated)  # each once, and all of them
    counts: dict[str, int] = {}
    for m in robot.partition.modules:
        counts[m.type] = counts.get(m.type, 0) + 1
    assert counts == EXPECTED_TYPES[name]
    for t in counts:  # instances of a type have the type's joint slots, in its order
        slots = {
            tuple(j.rsplit("/", 1)[-1] for j in m.joints) for m in robot.partition.modules if m.type == t
        }
        assert slots == {robot.partition.types[t]}


@pytest.mark.parametrize("name", sorted(EXPECTED_TYPES))
def test_locomotion_runs_on_gymnasium_models(name):
    """Warning-free stepping (the humanoid's own compile warns of MuJoCo's deprecated
    `settotalmass`, which it keeps: that is the model's, not the env's)."""
    robot = import_robot(ASSETS / f"{name}.xml")
    env = make_env(robot, task="locomotion-flat", num_envs=2, seed=0)
    obs = env.reset(seed=0)
    rng = np.random.default_rng(0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for _ in range(20):
            obs, reward, *_ = env.step(rng.uniform(-1, 1, (2, env.act_dim)))
    assert np.isfinite(obs).all() and np.isfinite(reward).all()
    assert not [str(w.message) for w in caught]
