"""dm_control interop: tasks as dm_env environments, robots as composer Entities in its arenas."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from _envs_common import ROBOTS, built  # noqa: E402
from dm_control import composer, mjcf  # noqa: E402
from dm_control.locomotion.arenas import corridors, floors  # noqa: E402
from dm_env import test_utils  # noqa: E402

from morphogen.envs.dm import DmEnv, RobotEntity  # noqa: E402
from morphogen.tasks import GraspTask, LocomotionTask  # noqa: E402


class LocomotionDmEnvTest(test_utils.EnvironmentTestMixin):
    def make_object_under_test(self):
        return DmEnv(built("centipede-6"), LocomotionTask(name="short", terrain="gap", episode_steps=20))


class GraspDmEnvTest(test_utils.EnvironmentTestMixin):
    def make_object_under_test(self):
        return DmEnv(built("claw-4"), GraspTask(name="short", object="sphere", episode_steps=20))


# EnvironmentTestMixin is written for absltest; give pytest a TestCase to collect.
import unittest  # noqa: E402

TestLocomotionDmEnv = type("TestLocomotionDmEnv", (LocomotionDmEnvTest, unittest.TestCase), {})
TestGraspDmEnv = type("TestGraspDmEnv", (GraspDmEnvTest, unittest.TestCase), {})


def test_dm_env_episode_ends_with_truncation():
    env = DmEnv(built("centipede-6"), LocomotionTask(name="short", episode_steps=5))
    ts = env.reset()
    assert ts.first()
    for _ in range(5):
        ts = env.step(np.zeros(env.action_spec().shape))
    assert ts.last() and ts.discount == 1.0
    assert env.step(np.zeros(env.action_spec().shape)).first()


@pytest.mark.parametrize("path", ROBOTS, ids=[p.stem for p in ROBOTS])
def test_every_robot_is_an_entity(path):
    entity = RobotEntity(built(path.stem))
    physics = mjcf.Physics.from_mjcf_model(entity.mjcf_model)
    assert physics.model.nu == len(entity.robot.partition.actuators) == len(entity.actuators)
    assert entity.root_body is not None


class _Walk(composer.Task):
    """Drop the walker in the arena and go nowhere: enough to step a composer.Environment."""

    def __init__(self, arena, walker):
        self._arena, self._walker = arena, walker

    @property
    def root_entity(self):
        return self._arena

    def initialize_episode(self, physics, random_state):
        self._walker.set_pose(physics, position=[0.3, 0.0, 0.5])

    def get_reward(self, physics):
        return 0.0


@pytest.mark.parametrize("arena_cls", [corridors.GapsCorridor, floors.Floor])
def test_centipede_steps_in_dm_control_arena(arena_cls):
    arena = arena_cls(corridor_length=8) if arena_cls is corridors.GapsCorridor else arena_cls()
    walker = RobotEntity(built("centipede-6"))
    arena.add_free_entity(walker)
    env = composer.Environment(_Walk(arena, walker), time_limit=0.5, random_state=0)
    ts = env.reset()
    spec = env.action_spec()
    start = env.physics.bind(walker.root_body).xpos.copy()
    rng = np.random.default_rng(0)
    while not ts.last():
        ts = env.step(rng.uniform(spec.minimum, spec.maximum))
    pos = env.physics.bind(walker.root_body).xpos
    assert np.isfinite(pos).all() and not np.allclose(pos, start)
