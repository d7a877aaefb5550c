"""Scenes: the robot plus what it acts on (floor, light; table and object for claws).

`scene_spec` gives a compilable MjSpec (robot + scene) for simulation; `scene_xml` gives the
Menagerie-style `scene.xml` that includes `robot.xml` instead of copying it.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import mujoco

from morphogen.build.assemble import BuiltRobot

WORLD_CONTYPE = 1
WORLD_CONAFFINITY = 1
TABLE_HEIGHT = 0.2  # m, top surface of the claw's table


@dataclass(frozen=True)
class SceneOptions:
    """What surrounds the robot. `object` is only used by claws."""

    floor_friction: float = 1.0
    object: str = "cube"  # cube | sphere
    object_size: float = 0.03  # m, half-size of the cube / radius of the sphere
    object_mass: float = 0.05  # kg


def _add_environment(mjspec: mujoco.MjSpec, robot: BuiltRobot, opts: SceneOptions) -> None:
    tex = mjspec.add_texture(
        name="grid",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        width=300,
        height=300,
        rgb1=[0.2, 0.3, 0.4],
        rgb2=[0.1, 0.2, 0.3],
    )
    mat = mjspec.add_material(name="grid", texrepeat=[8, 8], reflectance=0.1)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = tex.name
    world = mjspec.worldbody
    world.add_light(name="sun", pos=[0, 0, 3], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0, 0, 0.05],
        material="grid",
        friction=[opts.floor_friction, 0.005, 0.0001],
        contype=WORLD_CONTYPE,
        conaffinity=WORLD_CONAFFINITY,
    )
    if robot.is_claw:
        _add_table_and_object(world, opts)
    else:
        world.add_camera(
            name="track",
            mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM,
            pos=[0, -2.5, 1.2],
            xyaxes=[1, 0, 0, 0, 0.45, 0.9],
        )


def _add_table_and_object(world: mujoco.MjsBody, opts: SceneOptions) -> None:
    world.add_geom(
        name="table",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.3, 0.3, TABLE_HEIGHT / 2],
        pos=[0, 0, TABLE_HEIGHT / 2],
        rgba=[0.55, 0.4, 0.3, 1],
        contype=WORLD_CONTYPE,
        conaffinity=WORLD_CONAFFINITY,
    )
    s = opts.object_size
    obj = world.add_body(name="object", pos=[0, 0, TABLE_HEIGHT + s])
    obj.add_freejoint(name="object/root")
    shape = mujoco.mjtGeom.mjGEOM_BOX if opts.object == "cube" else mujoco.mjtGeom.mjGEOM_SPHERE
    obj.add_geom(
        name="object/geom",
        type=shape,
        size=[s, s, s],
        mass=opts.object_mass,
        rgba=[0.2, 0.8, 0.3, 1],
        friction=[1.5, 0.01, 0.001],
        condim=4,
        contype=WORLD_CONTYPE,
        conaffinity=WORLD_CONAFFINITY,
    )
    world.add_camera(name="front", pos=[0, -0.9, 0.55], xyaxes=[1, 0, 0, 0, 0.5, 0.87])


def scene_spec(robot: BuiltRobot, opts: SceneOptions = SceneOptions()) -> mujoco.MjSpec:
    """A fresh MjSpec of robot + scene, ready to compile."""
    mjspec = robot.mjspec.copy()
    _add_environment(mjspec, robot, opts)
    if robot.is_claw:
        # The object's free joint adds 7 qpos after the claw's joints: extend the home key.
        key = mjspec.key("home")
        key.qpos = list(key.qpos) + [0, 0, TABLE_HEIGHT + opts.object_size, 1, 0, 0, 0]
    return mjspec


def build_scene(robot: BuiltRobot, opts: SceneOptions = SceneOptions()) -> mujoco.MjModel:
    return scene_spec(robot, opts).compile()


def scene_xml(robot: BuiltRobot, opts: SceneOptions = SceneOptions()) -> str:
    """scene.xml text: the scene's own elements plus <include file="robot.xml"/>."""
    mjspec = mujoco.MjSpec()
    mjspec.modelname = f"{robot.name} scene"
    _add_environment(mjspec, robot, opts)
    root = ET.fromstring(mjspec.to_xml())
    for tag in ("compiler", "option", "size"):
        for el in root.findall(tag):
            root.remove(el)
    # No keyframe here: robot.xml's `home` is included, and MuJoCo pads a key shorter than nq
    # with qpos0, which puts the claw's object at its body pose on the table. Restating `home`
    # would be a repeated name and fail to load.
    root.insert(0, ET.Element("include", file="robot.xml"))
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"
