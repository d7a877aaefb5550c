"""dm_control interop: every task as a `dm_env.Environment`, every robot as a composer Entity.

    env = DmEnv("robots/centipede-6.yaml", "locomotion-gap")      # dm_env API
    walker = RobotEntity("robots/centipede-6.yaml")                 # composer.Entity
    arena = dm_control.locomotion.arenas.corridors.GapsCorridor()
    arena.add_free_entity(walker)

dm_control's MJCF parser reserves '/' for scoping, so the entity's names use '.' instead
(`seg0/left_leg/knee` -> `seg0.left_leg.knee`); `RobotEntity.mjcf_name` maps one to the other.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import dm_env
import numpy as np
from dm_control import composer, mjcf
from dm_env import specs

from morphogen.envs.batched import _load_robot, make_env

# Attributes that hold names or references to names in a robot XML.
_NAME_ATTRS = (
    "name",
    "joint",
    "body",
    "body1",
    "body2",
    "geom",
    "geom1",
    "geom2",
    "site",
    "tendon",
    "actuator",
    "target",
    "objname",
    "joint1",
    "joint2",
    "material",
    "texture",
    "hfield",
    "mesh",
    "class",
    "childclass",
)


class DmEnv(dm_env.Environment):
    """One env of `make_env` (no autoreset) behind the dm_env API. Observations: one float32
    array "observations" [obs_dim] (layout: `observation_structure`); discount 0 on termination."""

    def __init__(self, robot, task="locomotion-frozen", seed: int = 0, **options):
        self.env = make_env(robot, task, num_envs=1, seed=seed, nthread=1, autoreset=False, **options)
        self.observation_structure = self.env.observation_structure
        self._needs_reset = True

    def reset(self) -> dm_env.TimeStep:
        self._needs_reset = False
        # Continue the env's own seeded generators, so successive episodes differ.
        self.env._reset_envs(np.arange(1))
        return dm_env.restart(self.env._observe()[0])

    def step(self, action) -> dm_env.TimeStep:
        if self._needs_reset:
            return self.reset()
        obs, reward, terminated, truncated, _ = self.env.step(np.asarray(action)[None])
        if terminated[0]:
            self._needs_reset = True
            return dm_env.termination(float(reward[0]), obs[0])
        if truncated[0]:
            self._needs_reset = True
            return dm_env.truncation(float(reward[0]), obs[0])
        return dm_env.transition(float(reward[0]), obs[0])

    def observation_spec(self) -> specs.Array:
        return specs.Array((self.env.obs_dim,), np.float32, name="observations")

    def action_spec(self) -> specs.BoundedArray:
        return specs.BoundedArray((self.env.act_dim,), np.float64, -1.0, 1.0, name="actions")


def _dm_control_xml(xml: str) -> str:
    """Robot XML as dm_control wants it to attach: '/' -> '.' in names, no root free joint
    (composer's `add_free_entity` adds one), no keyframes (their qpos would not fit the arena)."""
    root = ET.fromstring(xml)
    for el in root.iter():
        for attr in _NAME_ATTRS:
            if attr in el.attrib:
                el.attrib[attr] = el.attrib[attr].replace("/", ".")
    for key in root.findall("keyframe"):
        root.remove(key)
    for size in root.findall("size"):
        size.attrib.pop("nkey", None)
    worldbody = root.find("worldbody")
    for body in worldbody.findall("body"):
        for free in body.findall("freejoint") + [j for j in body.findall("joint") if j.get("type") == "free"]:
            body.remove(free)
    return ET.tostring(root, encoding="unicode")


class RobotEntity(composer.Entity):
    """A built robot (YAML path or BuiltRobot) as a dm_control composer Entity."""

    def _build(self, robot):
        self.robot = _load_robot(robot)
        self._mjcf_root = mjcf.from_xml_string(_dm_control_xml(self.robot.xml))
        self._mjcf_root.model = self.robot.name.replace("/", ".")

    @property
    def mjcf_model(self):
        return self._mjcf_root

    @property
    def actuators(self):
        return tuple(self._mjcf_root.find_all("actuator"))

    @property
    def root_body(self):
        return self._mjcf_root.find("body", self.mjcf_name(self.robot.partition.root_body))

    @staticmethod
    def mjcf_name(name: str) -> str:
        return name.replace("/", ".")
