"""Robustness options (the reviewers' asks): sensor noise, missing velocities, weak or broken motors.

They are env options, not task fields, so one task can be evaluated under several of them.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import mujoco
import numpy as np


@dataclass(frozen=True)
class EnvOptions:
    """obs_noise_std:          std of Gaussian noise added to every observation entry.
    drop_joint_velocities:  zero the joint-velocity entry of every joint's local part.
    actuator_strength:      multiplies every actuator's gear (1.0 = as built).
    ctrl_limit:             fraction of each ctrlrange the actions may reach, in (0, 1].
    broken_joints:          joint names whose actuator has no effect (gear and ctrl zeroed).
    """

    obs_noise_std: float = 0.0
    drop_joint_velocities: bool = False
    actuator_strength: float = 1.0
    ctrl_limit: float = 1.0
    broken_joints: tuple[str, ...] = ()

    def __post_init__(self):
        if self.obs_noise_std < 0:
            raise ValueError(f"obs_noise_std must be >= 0, got {self.obs_noise_std}")
        if not 0 < self.ctrl_limit <= 1:
            raise ValueError(f"ctrl_limit must be in (0, 1], got {self.ctrl_limit}")
        if self.actuator_strength < 0:
            raise ValueError(f"actuator_strength must be >= 0, got {self.actuator_strength}")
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


def apply_to_model(
    model: mujoco.MjModel, options: EnvOptions, actuators: np.ndarray, broken: np.ndarray
) -> None:
    """Scale the gears of `actuators` (model ids) and zero the broken ones. Mutates `model`."""
    model.actuator_gear[actuators] *= options.actuator_strength
    model.actuator_gear[actuators[broken]] = 0.0
