"""A PNG thumbnail of the robot in its scene, rendered offscreen with MuJoCo's Renderer.

Offscreen rendering needs a headless OpenGL backend: `import morphogen` sets MUJOCO_GL=egl
when there is no display and the variable is unset (MuJoCo reads it once, at import).
"""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import mujoco
import numpy as np

from morphogen.build import BuiltRobot, build_scene


def framing_camera(model: mujoco.MjModel, data: mujoco.MjData) -> mujoco.MjvCamera:
    """A free camera that fits every geom that moves (the robot, a claw's object) from the front-left.

    World geoms (floor, table) are left out of the fit: a table would shrink a claw to a speck.
    """
    shown = model.geom_bodyid != 0
    points, radii = data.geom_xpos[shown], model.geom_rbound[shown]
    centre = points.mean(axis=0)
    reach = float((np.linalg.norm(points - centre, axis=1) + radii).max())
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = centre
    cam.distance = 2.6 * reach + 0.1  # 45 degree field of view: margin around the sphere
    cam.azimuth, cam.elevation = 135.0, -25.0
    return cam


def render(robot: BuiltRobot, width: int = 320, height: int = 240) -> np.ndarray:
    """RGB image [height, width, 3] uint8 of the robot's scene at its home pose."""
    model = build_scene(robot)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    try:
        renderer = mujoco.Renderer(model, height=height, width=width)
    except Exception as err:  # the GL backends raise assorted types
        raise RuntimeError(
            f"cannot render offscreen ({err}); set MUJOCO_GL=egl (or osmesa) before starting Python"
        ) from err
    with renderer:
        renderer.update_scene(data, camera=framing_camera(model, data))
        return renderer.render().copy()


def write_png(robot: BuiltRobot, path: str | Path, width: int = 320, height: int = 240) -> None:
    iio.imwrite(str(path), render(robot, width, height), extension=".png")
