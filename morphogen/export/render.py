"""A PNG thumbnail of the robot in its scene, rendered offscreen with MuJoCo's Renderer.

Offscreen rendering needs a headless OpenGL backend: `import morphogen` sets MUJOCO_GL=egl
when there is no display and the variable is unset (MuJoCo reads it once, at import).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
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
    if not _can_render_here():
        return _render_in_subprocess(robot, width, height)
    with mujoco.Renderer(model, height=height, width=width) as renderer:
        renderer.update_scene(data, camera=framing_camera(model, data))
        return renderer.render().copy()


def _can_render_here() -> bool:
    """Whether the GL backend mujoco chose at import can work in this process.

    Trying and failing is not an option: after a failed GLFW start, creating any Renderer in
    the same process aborts it.
    """
    from mujoco.rendering.classic import gl_context

    if getattr(gl_context, "_MUJOCO_GL", "") in ("egl", "osmesa"):
        return True
    return not sys.platform.startswith("linux") or bool(
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    )


def _render_in_subprocess(robot: BuiltRobot, width: int, height: int) -> np.ndarray:
    """Render in a fresh Python with MUJOCO_GL=egl: mujoco was imported here before MUJOCO_GL
    was set, so it picked GLFW, which has no display to use."""
    from morphogen.output import resolved_spec_yaml

    with tempfile.TemporaryDirectory() as tmp:
        spec, image = Path(tmp) / "spec.yaml", Path(tmp) / "image.npy"
        spec.write_text(resolved_spec_yaml(robot))
        env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"} | {"MUJOCO_GL": "egl"}
        command = [
            sys.executable,
            "-m",
            "morphogen.export.render",
            str(spec),
            str(image),
            str(width),
            str(height),
        ]
        done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=120)
        if done.returncode != 0:
            detail = done.stderr.strip().splitlines()[-1:] or ["no output"]
            raise RuntimeError(f"cannot render offscreen, even with MUJOCO_GL=egl: {detail[0]}")
        return np.load(image)


def _main(spec: str, image: str, width: str, height: str) -> None:
    from morphogen import build_file

    np.save(image, render(build_file(spec), int(width), int(height)))


def write_png(robot: BuiltRobot, path: str | Path, width: int = 320, height: int = 240) -> None:
    iio.imwrite(str(path), render(robot, width, height), extension=".png")


if __name__ == "__main__":
    _main(*sys.argv[1:5])
