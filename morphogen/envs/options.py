"""Robustness options (the reviewers' asks): sensor noise, missing velocities, weak or broken motors.

They are env options, not task fields, so one task can be evaluated under several of them.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import mujoco
import numpy as np

# The frames EnvOptions.local_frame may name (in kernels.FRAME_*'s order); the first is the default.
LOCAL_FRAMES = ("module", "module-relative", "root", "rest")


@dataclass(frozen=True)
class EnvOptions:
    """obs_noise_std:          std of Gaussian noise added to every observation entry.
    drop_joint_velocities:  zero the joint-velocity entry of every joint's local part.
    actuator_strength:      multiplies every motor's gear, and every position servo's kp and
                            damping (so a weak servo still aims at the same target) (1.0 = as built).
    ctrl_limit:             fraction of each ctrlrange the actions may reach, in (0, 1]; in a
                            grasp task's relative action mode, the fraction of the relative step.
    broken_joints:          joint names whose actuator has no effect (gear and ctrl zeroed).
    local_frame:            frame of each joint's local body pose (see LOCAL_FRAMES):
                            "module" (the MeMo reference code's for locomotion): the body's world
                            rotation and its position relative to its module's first joint's
                            body, world frame; "module-relative" (the reference's grasping code
                            as written): the rotation relative to that body too, the same position;
                            "root" (this project's earlier one): both relative to the root body,
                            in the root frame; "rest" (the reference's grasping envs as they
                            run): the "module-relative" pose at the rest configuration (the
                            home keyframe), the same every step: only angle and velocity move.
    """

    obs_noise_std: float = 0.0
    drop_joint_velocities: bool = False
    actuator_strength: float = 1.0
    ctrl_limit: float = 1.0
    broken_joints: tuple[str, ...] = ()
    local_frame: str = "module"  # a plain str: run configs carry env options as a dict

    def __post_init__(self):
        if self.obs_noise_std < 0:
            raise ValueError(f"obs_noise_std must be >= 0, got {self.obs_noise_std}")
        if not 0 < self.ctrl_limit <= 1:
            raise ValueError(f"ctrl_limit must be in (0, 1], got {self.ctrl_limit}")
        if self.actuator_strength < 0:
            raise ValueError(f"actuator_strength must be >= 0, got {self.actuator_strength}")
        if self.local_frame not in LOCAL_FRAMES:
            raise ValueError(
                f"local_frame must be one of {list(LOCAL_FRAMES)} ('module': the MeMo reference's for "
                f"locomotion, position relative to the module's first body, world rotation; "
                f"'module-relative': rotation relative to that body too (the reference's grasping "
                f"code as written); 'root': relative to the root body; 'rest': the 'module-relative' pose at rest, "
                f"constant, as the reference's grasping envs run), got {self.local_frame!r}"
            )
        object.__setattr__(self, "broken_joints", tuple(self.broken_joints))

    @classmethod
    def from_kwargs(cls, options: dict) -> EnvOptions:
        valid = {f.name for f in fields(cls)}
        unknown = sorted(set(options) - valid)
        if unknown:
            raise TypeError(f"unknown env options {unknown}; valid: {sorted(valid)}")
        return cls(**options)


def broken_actuators(options: EnvOptions, joints: tuple[str, ...]) -> np.ndarray:
    """Positions (in partition / action order) of the broken joints' actuators, [n_broken]."""
    unknown = sorted(set(options.broken_joints) - set(joints))
    if unknown:
        raise ValueError(
            f"broken_joints {unknown} are not actuated joints of this robot; joints: {list(joints)}"
        )
    return np.array([joints.index(j) for j in options.broken_joints], dtype=np.int64)


def position_servos(model: mujoco.MjModel, actuators: np.ndarray) -> np.ndarray:
    """[len(actuators)] bool: which of `actuators` (model ids) are MuJoCo position servos acting
    on their joint directly: gain kp (FIXED), bias -kp * length - kv * velocity (AFFINE, biasprm
    (0, -kp, -kv)), a joint transmission with gear 1, so ctrl is the joint's target position."""
    gain, bias = model.actuator_gainprm[actuators], model.actuator_biasprm[actuators]
    return (
        (model.actuator_gaintype[actuators] == mujoco.mjtGain.mjGAIN_FIXED)
        & (model.actuator_biastype[actuators] == mujoco.mjtBias.mjBIAS_AFFINE)
        & (gain[:, 0] > 0)
        & (bias[:, 0] == 0)
        & np.isclose(bias[:, 1], -gain[:, 0])
        & (model.actuator_trntype[actuators] == mujoco.mjtTrn.mjTRN_JOINT)
        & (model.actuator_gear[actuators, 0] == 1.0)
    )


def apply_to_model(
    model: mujoco.MjModel, options: EnvOptions, actuators: np.ndarray, broken: np.ndarray
) -> None:
    """Scale the strength of `actuators` (model ids) and zero the broken ones' gear (a zero gear
    gives a motor or a servo no moment on its joint: no effect). Mutates `model`.

    A motor's gear is scaled; a position servo's kp and kv are, not its gear (a gear g would
    move its target to ctrl / g)."""
    s = options.actuator_strength
    servo = actuators[position_servos(model, actuators)]
    model.actuator_gear[np.setdiff1d(actuators, servo)] *= s
    model.actuator_gainprm[servo, 0] *= s
    model.actuator_biasprm[servo, 1:3] *= s
    model.actuator_gear[actuators[broken]] = 0.0
