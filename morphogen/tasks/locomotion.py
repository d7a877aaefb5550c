"""Locomotion: walk along +x. Reward (paper form), per env, all terms reported by name:

    forward_velocity  = w_fwd * (root x after - root x before) / control dt
    forward_alignment = w_orient * (root x-axis . world x)
    upright           = w_orient * (root z-axis . world z)
    action_penalty    = -w_act * mean(action^2)

Terminated when the root's up axis z component falls below `flip_threshold` (flipped).

The root is free-floating (a free joint) or moves on joints of its own: slides, then at most
one hinge, each about a fixed world axis (the planar roots of dm_control's swimmer, cheetah,
walker: rootx/rooty slides and a rootz or rooty hinge). For those the global observation's
velocities are the root joints' (the velocity of the hinge's anchor and the hinge's rate), in
the root frame like a free root's.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numba import njit

from morphogen.build.assemble import BuiltRobot
from morphogen.build.scene import SceneOptions, scene_spec
from morphogen.build.terrain import add_terrain
from morphogen.tasks.config import LocomotionTask

GLOBAL_FIELDS = (("root_rotation", 9), ("root_linvel", 3), ("root_angvel", 3), ("root_height", 1))


class Locomotion:
    """The locomotion task bound to one compiled scene. Arrays are [N, ...] over envs."""

    global_fields = GLOBAL_FIELDS
    global_dim = sum(n for _, n in GLOBAL_FIELDS)

    def __init__(self, config: LocomotionTask, robot: BuiltRobot, model: mujoco.MjModel):
        self.config = config
        self.root = model.body(robot.partition.root_body).id
        root_joint = model.body_jntadr[self.root]
        if root_joint < 0:
            raise ValueError(
                f"locomotion needs a root that moves; {robot.name}'s root body "
                f"{robot.partition.root_body!r} has no joint (give it a free joint, or slides and a hinge)"
            )
        self.root_dof = int(model.jnt_dofadr[root_joint])
        self.root_axes = (
            None if model.jnt_type[root_joint] == mujoco.mjtJoint.mjJNT_FREE else root_axes(robot, model)
        )
        self.control_dt = model.opt.timestep * config.frame_skip

    @staticmethod
    def check_robot(robot: BuiltRobot) -> None:
        if robot.is_claw:
            raise ValueError(f"locomotion tasks need a walker; {robot.name} is a claw (use grasp-*)")

    @staticmethod
    def scene_spec(config: LocomotionTask, robot: BuiltRobot) -> mujoco.MjSpec:
        mjspec = scene_spec(robot, SceneOptions(floor_friction=config.friction))
        add_terrain(mjspec, config.terrain, config.friction, config.terrain_seed)
        return mjspec

    term_names = ("forward_velocity", "forward_alignment", "upright", "action_penalty")

    def global_obs(self, sim, out: np.ndarray) -> None:
        """out [N, 16]: root rotation (9, row-major), lin vel (3) and ang vel (3) in the root frame, z (1)."""
        if self.root_axes is None:
            _global_obs(sim.xpos, sim.xmat, sim.qvel, self.root, self.root_dof, out)
        else:
            _global_obs_jointed(sim.xpos, sim.xmat, sim.qvel, self.root, *self.root_axes, out)

    def snapshot(self, sim) -> np.ndarray:
        """What the reward needs from before the step: root x, [N]."""
        return sim.xpos[:, self.root, 0].copy()

    def evaluate(self, sim, before: np.ndarray, action: np.ndarray, global_out: np.ndarray):
        """After a step: the global obs into global_out (one call instead of two), and terms
        [4, N] (rows in term_names order), terminated [N], success (None: locomotion has none)."""
        c, n = self.config, len(before)
        terms, terminated = np.empty((4, n)), np.empty(n, dtype=np.bool_)
        weights = (c.forward_weight / self.control_dt, c.orientation_weight, c.action_weight)
        if self.root_axes is None:
            _evaluate(
                sim.xpos, sim.xmat, sim.qvel, self.root, self.root_dof, before, action, *weights,
                c.flip_threshold, global_out, terms, terminated,
            )  # fmt: skip
        else:
            _global_obs_jointed(sim.xpos, sim.xmat, sim.qvel, self.root, *self.root_axes, global_out)
            _terms(
                sim.xpos, sim.xmat, self.root, before, action, *weights, c.flip_threshold, terms, terminated
            )
        return terms, terminated, None


def root_axes(robot: BuiltRobot, model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A jointed root's (dofs [k], linear axes [k, 3], angular axes [k, 3]) in the world frame:
    a slide's axis is linear, a hinge's angular. Refuses what a fixed-axis map cannot describe."""
    root = model.body(robot.partition.root_body).id
    first, count = model.body_jntadr[root], model.body_jntnum[root]
    where = f"{robot.name}'s root body {robot.partition.root_body!r}"
    if model.body_parentid[root] != 0:
        raise ValueError(
            f"locomotion: {where} is not a child of the world, so its joints do not move it in the world"
        )
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    dofs, lin, ang, hinges = [], [], [], 0
    slide, hinge = int(mujoco.mjtJoint.mjJNT_SLIDE), int(mujoco.mjtJoint.mjJNT_HINGE)
    for j in range(first, first + count):
        kind = int(model.jnt_type[j])
        if kind not in (slide, hinge):
            raise ValueError(
                f"locomotion: {where} has a {mujoco.mjtJoint(kind).name} joint among others; "
                "a root moves on one free joint, or on slides and at most one hinge"
            )
        if kind == slide and hinges:
            raise ValueError(
                f"locomotion: in {where} the slide {model.joint(j).name!r} comes after a hinge, "
                "so its axis turns with it; put the slides first"
            )
        hinges += kind == hinge
        if hinges > 1:
            raise ValueError(f"locomotion: {where} has more than one hinge; one hinge (or a free joint) only")
        axis = data.xaxis[j].copy()
        dofs.append(model.jnt_dofadr[j])
        lin.append(axis if kind == slide else np.zeros(3))
        ang.append(axis if kind == hinge else np.zeros(3))
    return np.array(dofs, dtype=np.int64), np.array(lin), np.array(ang)


# Compiled (see morphogen/envs/kernels.py for why); i is the env, R the root's rotation.
@njit(cache=True, nogil=True)
def _global_obs(xpos, xmat, qvel, root, root_dof, out):
    for i in range(out.shape[0]):
        for k in range(9):
            out[i, k] = xmat[i, root, k]
        for a in range(3):  # free joint: linear velocity in the world frame -> R^T v
            s = 0.0
            for k in range(3):
                s += xmat[i, root, 3 * k + a] * qvel[i, root_dof + k]
            out[i, 9 + a] = s
            out[i, 12 + a] = qvel[i, root_dof + 3 + a]  # angular velocity: already body frame
        out[i, 15] = xpos[i, root, 2]


@njit(cache=True, nogil=True)
def _global_obs_jointed(xpos, xmat, qvel, root, dofs, lin_axes, ang_axes, out):
    """As _global_obs, for a root on slides and a hinge: world velocities sum axis * qvel,
    then turn into the root frame (R^T v)."""
    for i in range(out.shape[0]):
        for k in range(9):
            out[i, k] = xmat[i, root, k]
        for a in range(3):
            lin, ang = 0.0, 0.0
            for k in range(3):
                v, w = 0.0, 0.0
                for d in range(dofs.shape[0]):
                    v += lin_axes[d, k] * qvel[i, dofs[d]]
                    w += ang_axes[d, k] * qvel[i, dofs[d]]
                lin += xmat[i, root, 3 * k + a] * v
                ang += xmat[i, root, 3 * k + a] * w
            out[i, 9 + a] = lin
            out[i, 12 + a] = ang
        out[i, 15] = xpos[i, root, 2]


@njit(cache=True, nogil=True)
def _terms(xpos, xmat, root, before, action, w_velocity, w_orient, w_action, flip, terms, terminated):
    n, m = action.shape
    for i in range(n):
        square = 0.0
        for k in range(m):
            square += action[i, k] * action[i, k]
        terms[0, i] = w_velocity * (xpos[i, root, 0] - before[i])
        terms[1, i] = w_orient * xmat[i, root, 0]  # root x-axis . world x
        terms[2, i] = w_orient * xmat[i, root, 8]  # root z-axis . world z
        terms[3, i] = -w_action * square / m
        terminated[i] = xmat[i, root, 8] < flip


@njit(cache=True, nogil=True)
def _evaluate(xpos, xmat, qvel, root, root_dof, before, action, w_velocity, w_orient, w_action, flip,
              global_out, terms, terminated):  # fmt: skip
    _global_obs(xpos, xmat, qvel, root, root_dof, global_out)
    _terms(xpos, xmat, root, before, action, w_velocity, w_orient, w_action, flip, terms, terminated)
