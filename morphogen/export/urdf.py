"""URDF export via yourdfpy: one link per MuJoCo body, joints with the same names and limits.

URDF allows one joint per link, so a body with k joints (a thigh's hip_yaw + hip_pitch) becomes
k-1 massless frame links `<joint>/frame` followed by the body's link. The root's free joint
is URDF's implicit floating base, so it is not written. Capsules, which URDF lacks, become a
cylinder plus a sphere at each end.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import yourdfpy

from morphogen.build import BuiltRobot

# Keyed by int: model.jnt_type holds numpy ints, which do not hash like the enum members.
_JOINT_TYPES = {int(mujoco.mjtJoint.mjJNT_HINGE): "revolute", int(mujoco.mjtJoint.mjJNT_SLIDE): "prismatic"}
VELOCITY_LIMIT = 10.0  # rad/s or m/s: URDF requires one; MuJoCo has no such limit


def pose(pos, quat=(1.0, 0.0, 0.0, 0.0)) -> np.ndarray:
    """4x4 homogeneous transform from a MuJoCo position and (w, x, y, z) quaternion."""
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.asarray(quat, dtype=float))
    out = np.eye(4)
    out[:3, :3] = rot.reshape(3, 3)
    out[:3, 3] = pos
    return out


def to_urdf(robot: BuiltRobot) -> yourdfpy.URDF:
    """The robot as an in-memory yourdfpy URDF (no meshes)."""
    model = robot.model
    links, joints = [], []
    needs_world = any(model.body_parentid[b] == 0 and model.body_jntnum[b] > 0 for b in _hinged_roots(model))
    if needs_world:
        links.append(yourdfpy.Link(name="world"))
    for body in range(1, model.nbody):
        body_links, body_joints = _body(model, body)
        links += body_links
        joints += body_joints
    urdf_robot = yourdfpy.Robot(name=robot.name, links=links, joints=joints)
    return yourdfpy.URDF(robot=urdf_robot, build_scene_graph=False, load_meshes=False)


def write_urdf(robot: BuiltRobot, path: str | Path) -> None:
    to_urdf(robot).write_xml_file(str(path))


def _hinged_roots(model: mujoco.MjModel) -> list[int]:
    """Bodies hanging from the world by actuated (non-free) joints, like the claw's arm."""
    free = mujoco.mjtJoint.mjJNT_FREE
    return [
        b
        for b in range(1, model.nbody)
        if model.body_parentid[b] == 0 and all(model.jnt_type[j] != free for j in _joints_of(model, b))
    ]


def _joints_of(model: mujoco.MjModel, body: int) -> range:
    start = model.body_jntadr[body]
    return range(start, start + model.body_jntnum[body]) if start >= 0 else range(0)


def _body(model: mujoco.MjModel, body: int) -> tuple[list[yourdfpy.Link], list[yourdfpy.Joint]]:
    """The URDF links and joints for one MuJoCo body (frame links first, body link last)."""
    name = model.body(body).name
    hinges = [j for j in _joints_of(model, body) if int(model.jnt_type[j]) in _JOINT_TYPES]
    offset = model.jnt_pos[hinges[0]] if hinges else np.zeros(3)  # the link frame sits on the joint
    parent_name, parent_offset = _parent_frame(model, body)
    origin = pose(-parent_offset) @ pose(model.body_pos[body], model.body_quat[body]) @ pose(offset)
    links, joints = [], []
    for k, j in enumerate(hinges):
        child = name if k == len(hinges) - 1 else f"{model.joint(j).name}/frame"
        joints.append(_joint(model, j, parent_name, child, origin if k == 0 else np.eye(4)))
        if child != name:
            links.append(yourdfpy.Link(name=child))
        parent_name = child
    if not hinges and parent_name:
        joints.append(
            yourdfpy.Joint(name=f"{name}/fixed", type="fixed", parent=parent_name, child=name, origin=origin)
        )
    links.append(_link(model, body, name, offset))
    return links, joints


def _parent_frame(model: mujoco.MjModel, body: int) -> tuple[str, np.ndarray]:
    """URDF parent link name and its joint offset; '' for a floating root (free joint)."""
    parent = model.body_parentid[body]
    if parent == 0:
        return ("world" if body in _hinged_roots(model) else "", np.zeros(3))
    hinges = [j for j in _joints_of(model, parent) if int(model.jnt_type[j]) in _JOINT_TYPES]
    return model.body(parent).name, (model.jnt_pos[hinges[0]] if hinges else np.zeros(3))


def _joint(model: mujoco.MjModel, j: int, parent: str, child: str, origin: np.ndarray) -> yourdfpy.Joint:
    lower, upper = (float(v) for v in model.jnt_range[j])
    return yourdfpy.Joint(
        name=model.joint(j).name,
        type=_JOINT_TYPES[int(model.jnt_type[j])],
        parent=parent,
        child=child,
        origin=origin,
        axis=np.array(model.jnt_axis[j], dtype=float),
        limit=yourdfpy.Limit(effort=_effort(model, j), velocity=VELOCITY_LIMIT, lower=lower, upper=upper),
        dynamics=yourdfpy.Dynamics(damping=float(model.dof_damping[model.jnt_dofadr[j]]), friction=0.0),
    )


def _effort(model: mujoco.MjModel, j: int) -> float:
    """Largest force the joint's actuator can apply: |gear| x |ctrl| for motors, else forcerange."""
    for a in range(model.nu):
        if model.actuator_trnid[a, 0] == j:
            if model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE:
                return float(abs(model.actuator_gear[a, 0]) * np.abs(model.actuator_ctrlrange[a]).max())
            kp = model.actuator_gainprm[a, 0]
            return float(kp * np.ptp(model.actuator_ctrlrange[a]))
    return 0.0


def _link(model: mujoco.MjModel, body: int, name: str, offset: np.ndarray) -> yourdfpy.Link:
    shift = pose(-offset)
    shapes = []
    for g in range(model.body_geomadr[body], model.body_geomadr[body] + model.body_geomnum[body]):
        for k, (geometry, local) in enumerate(_primitives(model, g)):
            geom_name = model.geom(g).name or f"{name}/geom{g}"
            origin = shift @ pose(model.geom_pos[g], model.geom_quat[g]) @ local
            shapes.append((f"{geom_name}/{k}", origin, geometry, model.geom_rgba[g]))
    visuals = [
        yourdfpy.Visual(
            name=n,
            origin=o,
            geometry=geo,
            material=yourdfpy.Material(
                name=f"{n}/rgba", color=yourdfpy.Color(rgba=np.array(rgba, dtype=float))
            ),
        )
        for n, o, geo, rgba in shapes
    ]
    collisions = [yourdfpy.Collision(name=n, origin=o, geometry=geo) for n, o, geo, _ in shapes]
    return yourdfpy.Link(
        name=name, inertial=_inertial(model, body, shift), visuals=visuals, collisions=collisions
    )


def _inertial(model: mujoco.MjModel, body: int, shift: np.ndarray) -> yourdfpy.Inertial:
    return yourdfpy.Inertial(
        origin=shift @ pose(model.body_ipos[body], model.body_iquat[body]),
        mass=float(model.body_mass[body]),
        inertia=np.diag(model.body_inertia[body]).astype(float),
    )


def _primitives(model: mujoco.MjModel, g: int) -> list[tuple[yourdfpy.Geometry, np.ndarray]]:
    """URDF shapes (with poses in the geom frame) approximating MuJoCo geom `g`."""
    size, kind = model.geom_size[g], model.geom_type[g]
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return [(yourdfpy.Geometry(sphere=yourdfpy.Sphere(radius=float(size[0]))), np.eye(4))]
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return [(yourdfpy.Geometry(box=yourdfpy.Box(size=2.0 * np.array(size, dtype=float))), np.eye(4))]
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return [(_cylinder(size[0], 2 * size[1]), np.eye(4))]
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        cap = yourdfpy.Geometry(sphere=yourdfpy.Sphere(radius=float(size[0])))
        ends = [(cap, pose((0.0, 0.0, sign * size[1]))) for sign in (1.0, -1.0)]
        return [(_cylinder(size[0], 2 * size[1]), np.eye(4)), *ends]
    raise ValueError(f"geom '{model.geom(g).name}' has a type URDF export does not handle: {kind}")


def _cylinder(radius: float, length: float) -> yourdfpy.Geometry:
    return yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=float(radius), length=float(length)))
