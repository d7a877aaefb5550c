"""Locomotion: walk along +x. Reward (paper form), per env, all terms reported by name:

    forward_velocity  = w_fwd * (root x after - root x before) / control dt
    forward_alignment = w_orient * (root x-axis . world x)
    upright           = w_orient * (root z-axis . world z)
    action_penalty    = -w_act * mean(action^2)

Terminated when the root's up axis z component falls below `flip_threshold` (flipped).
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
        if root_joint < 0 or model.jnt_type[root_joint] != mujoco.mjtJoint.mjJNT_FREE:
            raise ValueError(f"locomotion needs a free-floating root; {robot.name}'s root is fixed")
        self.root_dof = int(model.jnt_dofadr[root_joint])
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
        _global_obs(sim.xpos, sim.xmat, sim.qvel, self.root, self.root_dof, out)

    def snapshot(self, sim) -> np.ndarray:
        """What the reward needs from before the step: root x, [N]."""
        return sim.xpos[:, self.root, 0].copy()

    def evaluate(self, sim, before: np.ndarray, action: np.ndarray, global_out: np.ndarray):
        """After a step: the global obs into global_out (one call instead of two), and terms
        [4, N] (rows in term_names order), terminated [N], success (None: locomotion has none)."""
        c, n = self.config, len(before)
        terms, terminated = np.empty((4, n)), np.empty(n, dtype=np.bool_)
        weights = (c.forward_weight / self.control_dt, c.orientation_weight, c.action_weight)
        _evaluate(
            sim.xpos, sim.xmat, sim.qvel, self.root, self.root_dof, before, action, *weights,
            c.flip_threshold, global_out, terms, terminated,
        )  # fmt: skip
        return terms, terminated, None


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
def _evaluate(xpos, xmat, qvel, root, root_dof, before, action, w_velocity, w_orient, w_action, flip,
              global_out, terms, terminated):  # fmt: skip
    _global_obs(xpos, xmat, qvel, root, root_dof, global_out)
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
