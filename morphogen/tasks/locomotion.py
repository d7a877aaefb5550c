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

    def root_frame(self, sim) -> tuple[np.ndarray, np.ndarray]:
        """(R [N, 3, 3], p [N, 3]) of the root body."""
        return sim.xmat[:, self.root].reshape(-1, 3, 3), sim.xpos[:, self.root]

    def global_obs(self, sim) -> np.ndarray:
        """[N, 16]: root rotation (9, row-major), lin vel (3) and ang vel (3) in the root frame, z (1)."""
        rot, pos = self.root_frame(sim)
        qvel = sim.qvel[:, self.root_dof : self.root_dof + 6]
        linvel = np.einsum("nji,nj->ni", rot, qvel[:, :3])  # free joint: world-frame linear vel
        angvel = qvel[:, 3:]  # free joint: angular velocity is already in the body frame
        return np.concatenate([rot.reshape(-1, 9), linvel, angvel, pos[:, 2:3]], axis=1)

    def snapshot(self, sim) -> np.ndarray:
        """What the reward needs from before the step: root x, [N]."""
        return sim.xpos[:, self.root, 0].copy()

    def reward_terms(self, sim, before: np.ndarray, action: np.ndarray) -> dict[str, np.ndarray]:
        c = self.config
        rot, pos = self.root_frame(sim)
        return {
            "forward_velocity": c.forward_weight * (pos[:, 0] - before) / self.control_dt,
            "forward_alignment": c.orientation_weight * rot[:, 0, 0],
            "upright": c.orientation_weight * rot[:, 2, 2],
            "action_penalty": -c.action_weight * np.mean(action**2, axis=1),
        }

    def terminated(self, sim) -> np.ndarray:
        return sim.xmat[:, self.root, 8] < self.config.flip_threshold

    def success(self, sim) -> np.ndarray | None:
        return None
