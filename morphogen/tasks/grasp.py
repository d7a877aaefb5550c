"""Grasp-and-lift for claws: an object on the table, lift it `target_lift` above its rest height.

Reward per env, all terms reported by name:

    reach          = -w_reach * mean over fingertips of |tip - object|   (m)
    lift           =  w_lift * clip((z_obj - z_rest) / target_lift, 0, 1)
    action_penalty = -w_act * mean(action^2)

success (info["success"], at episode end) = object centre above z_rest + target_lift.
Terminated when the object falls off the table.
"""

from __future__ import annotations

import mujoco
import numpy as np

from morphogen.build.assemble import BuiltRobot
from morphogen.build.scene import TABLE_HEIGHT, SceneOptions, scene_spec

GLOBAL_FIELDS = (
    ("palm_pos", 3),
    ("palm_rotation", 9),
    ("palm_linvel", 3),
    ("object_pos", 3),
    ("object_linvel", 3),
    ("object_minus_palm", 3),
)


class Grasp:
    """The grasp task bound to one compiled scene. Arrays are [N, ...] over envs."""

    global_fields = GLOBAL_FIELDS
    global_dim = sum(n for _, n in GLOBAL_FIELDS)

    def __init__(self, config, robot: BuiltRobot, model: mujoco.MjModel):
        self.config = config
        self.palm = model.body("palm").id
        self.palm_root = int(model.body_rootid[self.palm])
        self.object = model.body("object").id
        self.object_dof = int(model.jnt_dofadr[model.body_jntadr[self.object]])
        self.tip_geoms = np.array(
            [self._tip_geom(model, m.bodies[-1]) for m in robot.partition.modules if m.type != "arm"]
        )
        self.rest_z = TABLE_HEIGHT + config.object_size

    @staticmethod
    def _tip_geom(model: mujoco.MjModel, body: str) -> int:
        # The last body of a finger module is its distal phalanx; its first geom's centre
        # stands for the fingertip (no sites are built).
        return int(model.body_geomadr[model.body(body).id])

    @staticmethod
    def check_robot(robot: BuiltRobot) -> None:
        if not robot.is_claw:
            raise ValueError(f"grasp tasks need a claw; {robot.name} is a {robot.spec.kind}")

    @staticmethod
    def scene_spec(config, robot: BuiltRobot) -> mujoco.MjSpec:
        return scene_spec(robot, SceneOptions(object=config.object, object_size=config.object_size))

    def global_obs(self, sim) -> np.ndarray:
        """[N, 24]: palm pos, rotation (9), lin vel; object pos, lin vel, object - palm (world)."""
        palm = sim.xpos[:, self.palm]
        obj = sim.xpos[:, self.object]
        # cvel is [ang, lin] at the subtree com of the body's root: move it to the palm origin.
        cvel = sim.cvel[:, self.palm]
        lever = palm - sim.subtree_com[:, self.palm_root]
        palm_vel = cvel[:, 3:] + np.cross(cvel[:, :3], lever)
        obj_vel = sim.qvel[:, self.object_dof : self.object_dof + 3]
        return np.concatenate([palm, sim.xmat[:, self.palm], palm_vel, obj, obj_vel, obj - palm], axis=1)

    def snapshot(self, sim) -> None:
        return None

    def reward_terms(self, sim, before, action: np.ndarray) -> dict[str, np.ndarray]:
        c = self.config
        obj = sim.xpos[:, self.object]
        tips = sim.geom_xpos[:, self.tip_geoms]  # [N, fingers, 3]
        reach = np.linalg.norm(tips - obj[:, None], axis=2).mean(axis=1)
        lift = np.clip((obj[:, 2] - self.rest_z) / c.target_lift, 0.0, 1.0)
        return {
            "reach": -c.reach_weight * reach,
            "lift": c.lift_weight * lift,
            "action_penalty": -c.action_weight * np.mean(action**2, axis=1),
        }

    def terminated(self, sim) -> np.ndarray:
        return sim.xpos[:, self.object, 2] < TABLE_HEIGHT - 0.05

    def success(self, sim) -> np.ndarray:
        return sim.xpos[:, self.object, 2] > self.rest_z + self.config.target_lift
