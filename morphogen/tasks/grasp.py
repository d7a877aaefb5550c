"""Grasp-and-lift for claws: an object on the table, lift it `target_lift` above its rest height.

Reward per env, all terms reported by name:

    reach          = -w_reach * mean over fingertips of |tip - object|   (m)
    lift           =  w_lift * clip((z_obj - z_rest) / target_lift, 0, 1)
                      (lift_clip False: not clipped; lift_gate > 0: 0 unless every fingertip
                      is within lift_gate of the object's centre, the reference's "in contact")
    action_penalty = -w_act * mean(action^2)

success (info["success"], at episode end) = object centre above z_rest + target_lift.
Terminated when the object falls off the table.

Actions (GraspTask.action_mode; the env applies them, morphogen/envs/batched.py): "relative"
(default, the MeMo reference code's) sets each joint's position-servo target to
clip(q + relative_scale * a, joint range), relative_scale 0.12 (rad on the fingers' hinges, m on
the arm's lift), so the claw's joints must be position servos, as the shipped claws' are;
"absolute" maps a linearly onto each actuator's ctrlrange.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numba import njit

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
        # Fingers by their kind, not their type name: a YAML `type:` may rename any module.
        fingers = [m for m in robot.partition.modules if m.kind == "finger"]
        if not fingers:
            raise ValueError(
                f"{robot.name}'s partition has no module of kind 'finger' to take fingertips from"
            )
        self.tip_geoms = np.array([self._tip_geom(model, m.bodies[-1]) for m in fingers])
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

    term_names = ("reach", "lift", "action_penalty")

    def global_obs(self, sim, out: np.ndarray) -> None:
        """out [N, 24]: palm pos, rotation (9), lin vel; object pos, lin vel, object - palm (world)."""
        _global_obs(
            sim.xpos, sim.xmat, sim.cvel, sim.subtree_com, sim.qvel, self.palm, self.palm_root, self.object,
            self.object_dof, out,
        )  # fmt: skip

    def snapshot(self, sim) -> None:
        return None

    def evaluate(self, sim, before, action: np.ndarray, global_out: np.ndarray):
        """After a step: the global obs into global_out (one call instead of two), and terms
        [3, N] (rows in term_names order), terminated [N], success [N]."""
        self.global_obs(sim, global_out)
        c, n = self.config, action.shape[0]
        terms = np.empty((3, n))
        terminated, success = np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.bool_)
        _evaluate(
            sim.xpos, sim.geom_xpos, self.object, self.tip_geoms, action,
            c.reach_weight, c.lift_weight, c.action_weight, self.rest_z, c.target_lift, TABLE_HEIGHT - 0.05,
            c.lift_gate, c.lift_clip, terms, terminated, success,
        )  # fmt: skip
        return terms, terminated, success


# Compiled (see morphogen/envs/kernels.py for why); i is the env.
@njit(cache=True, nogil=True)
def _global_obs(xpos, xmat, cvel, subtree_com, qvel, palm, palm_root, obj, object_dof, out):
    for i in range(out.shape[0]):
        for a in range(3):
            out[i, a] = xpos[i, palm, a]
            out[i, 15 + a] = xpos[i, obj, a]
            out[i, 18 + a] = qvel[i, object_dof + a]  # free joint: world-frame linear velocity
            out[i, 21 + a] = xpos[i, obj, a] - xpos[i, palm, a]
        for k in range(9):
            out[i, 3 + k] = xmat[i, palm, k]
        # cvel is [angular, linear] at the subtree com of the palm's root body: move the linear
        # part to the palm origin, v + w x lever.
        l0 = xpos[i, palm, 0] - subtree_com[i, palm_root, 0]
        l1 = xpos[i, palm, 1] - subtree_com[i, palm_root, 1]
        l2 = xpos[i, palm, 2] - subtree_com[i, palm_root, 2]
        w = cvel[i, palm]
        out[i, 12] = w[3] + w[1] * l2 - w[2] * l1
        out[i, 13] = w[4] + w[2] * l0 - w[0] * l2
        out[i, 14] = w[5] + w[0] * l1 - w[1] * l0


@njit(cache=True, nogil=True)
def _evaluate(xpos, geom_xpos, obj, tips, action, w_reach, w_lift, w_action, rest_z, target_lift, fall_z,
              gate, clip_lift, terms, terminated, success):  # fmt: skip
    n, m = action.shape
    for i in range(n):
        reach = 0.0
        all_near = True
        for t in tips:
            d = 0.0
            for a in range(3):
                d += (geom_xpos[i, t, a] - xpos[i, obj, a]) ** 2
            d = np.sqrt(d)
            reach += d
            all_near = all_near and d < gate
        square = 0.0
        for k in range(m):
            square += action[i, k] * action[i, k]
        z = xpos[i, obj, 2]
        terms[0, i] = -w_reach * reach / len(tips)
        lift = (z - rest_z) / target_lift
        if clip_lift:
            lift = min(max(lift, 0.0), 1.0)
        terms[1, i] = w_lift * lift if gate <= 0.0 or all_near else 0.0
        terms[2, i] = -w_action * square / m
        terminated[i] = z < fall_z
        success[i] = z > rest_z + target_lift
