"""The rest-pose robot (its `home` key) as one mesh file via trimesh: GLB (coloured) or STL."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import trimesh

from morphogen.build import BuiltRobot


def rest_pose(robot: BuiltRobot) -> mujoco.MjData:
    """MjData of the robot alone at its `home` key, with world poses computed (mj_forward)."""
    model = robot.model
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    return data


def to_scene(robot: BuiltRobot) -> trimesh.Scene:
    """A trimesh Scene with one node per robot geom, at its world pose in the rest pose."""
    model, data = robot.model, rest_pose(robot)
    scene = trimesh.Scene()
    for g in range(model.ngeom):
        mesh = _primitive(model, g)
        rgba = (np.clip(model.geom_rgba[g], 0, 1) * 255).astype(np.uint8)
        mesh.visual = trimesh.visual.ColorVisuals(mesh, face_colors=np.tile(rgba, (len(mesh.faces), 1)))
        transform = np.eye(4)
        transform[:3, :3] = data.geom_xmat[g].reshape(3, 3)
        transform[:3, 3] = data.geom_xpos[g]
        scene.add_geometry(mesh, node_name=model.geom(g).name or f"geom{g}", transform=transform)
    return scene


def write_mesh(robot: BuiltRobot, path: str | Path) -> None:
    """Write `.glb` (a scene, colours kept) or `.stl` (one merged mesh) by the file's suffix."""
    path = Path(path)
    scene = to_scene(robot)
    if path.suffix.lower() == ".stl":
        scene.to_mesh().export(str(path), file_type="stl")
    elif path.suffix.lower() == ".glb":
        path.write_bytes(scene.export(file_type="glb"))
    else:
        raise ValueError(f"{path}: mesh export writes .glb or .stl, not '{path.suffix}'")


def _primitive(model: mujoco.MjModel, g: int) -> trimesh.Trimesh:
    """A trimesh of geom `g` in its own frame (capsules and cylinders along z, like MuJoCo)."""
    size, kind = model.geom_size[g], model.geom_type[g]
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return trimesh.creation.icosphere(subdivisions=2, radius=size[0])
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return trimesh.creation.capsule(height=2 * size[1], radius=size[0], count=[16, 16])
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=24)
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return trimesh.creation.box(extents=2 * size)
    raise ValueError(f"geom '{model.geom(g).name}' has a type mesh export does not handle: {kind}")
