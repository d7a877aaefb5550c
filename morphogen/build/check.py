"""A short simulation that catches designs MuJoCo compiles but cannot simulate."""

from __future__ import annotations

import mujoco
import numpy as np

from morphogen.build.assemble import BuiltRobot
from morphogen.build.scene import build_scene


def simulate(
    robot: BuiltRobot, seconds: float, rng: np.random.Generator
) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """Step the robot's scene from `home` for `seconds` under uniform random control."""
    model = build_scene(robot)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    for _ in range(int(round(seconds / model.opt.timestep))):
        data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)
    return model, data


def simulation_problems(robot: BuiltRobot, seconds: float = 1.0, seed: int = 0) -> list[str]:
    """Why the design misbehaves in a short random-control run: MuJoCo warnings or NaN state."""
    model, data = simulate(robot, seconds, np.random.default_rng(seed))
    problems = [
        f"MuJoCo warning {mujoco.mjtWarning(i).name} x{int(w.number)} in {seconds:g} s of random control"
        for i, w in enumerate(data.warning)
        if w.number > 0
    ]
    if not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
        problems.append(f"state became NaN/inf in {seconds:g} s of random control")
    return problems
