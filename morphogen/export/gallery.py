"""A gallery of robots: one small PNG thumbnail each and a README.md table of them.

Every file is written all or nothing: to a temporary name in the same folder, then renamed.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

from morphogen.build import BuiltRobot
from morphogen.report import summarize

WIDTH, HEIGHT = 320, 240
GL_HINT = "set MUJOCO_GL=egl (Mesa's EGL works headless) and run again"


class NoOffscreenGL(RuntimeError):
    """No offscreen OpenGL context can be made in this process or a fresh one."""


def offscreen_gl_error() -> str | None:
    """Why no offscreen GL context can be made here, or None. When mujoco's chosen backend
    cannot work in this process (GLFW, no display), render() uses a fresh Python with
    MUJOCO_GL=egl, whose failure shows up as a RuntimeError at the first render instead."""
    import mujoco

    from morphogen.export.render import _can_render_here

    if not _can_render_here():
        return None
    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
    try:
        renderer = mujoco.Renderer(model, height=8, width=8)
    except (ImportError, RuntimeError, mujoco.FatalError) as err:
        return f"{type(err).__name__}: {err}"
    renderer.close()
    return None


def _write_atomically(path: Path, write: Callable[[Path], None]) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes it 0600; give it a normal file's mode
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_thumbnail(robot: BuiltRobot, folder: Path, width: int = WIDTH, height: int = HEIGHT) -> Path:
    """folder/<robot name>.png; raises NoOffscreenGL when no GL context can be made."""
    import mujoco

    from morphogen.export.render import render

    try:
        image = render(robot, width, height)
    except (ImportError, RuntimeError, mujoco.FatalError) as err:
        raise NoOffscreenGL(f"{type(err).__name__}: {err}") from err
    path = folder / f"{robot.name}.png"
    # A 256-colour adaptive palette: about half the bytes of RGB, no visible loss at this size.
    # Pillow comes with imageio.
    from PIL import Image

    paletted = Image.fromarray(image).quantize(256, method=Image.Quantize.MEDIANCUT)
    _write_atomically(path, lambda tmp: paletted.save(tmp, format="PNG", optimize=True))
    return path


def gallery_table(robots: list[BuiltRobot]) -> str:
    """The Markdown of docs/gallery/README.md: one row per robot, thumbnails beside it."""
    lines = [
        "# Gallery",
        "",
        "Every shipped robot at its home pose (kind `imported`: robots/imported/, made by `morphogen import`).",
        "Made by `morphogen gallery --out docs/gallery`",
        "(needs an offscreen OpenGL context: `MUJOCO_GL=egl`).",
        "",
        "| thumbnail | robot | kind | modules | module types | joints |",
        "|---|---|---|---|---|---|",
    ]
    for robot in robots:
        s = summarize(robot)
        types = ", ".join(f"{t} x{n}" for t, n in s.modules.items())
        lines.append(
            f"| ![{s.name}]({s.name}.png) | {s.name} | {s.kind} | {sum(s.modules.values())} "
            f"| {types} | {s.joints} |"
        )
    return "\n".join(lines) + "\n"


def write_gallery_readme(robots: list[BuiltRobot], folder: Path) -> Path:
    path = folder / "README.md"
    text = gallery_table(robots)
    _write_atomically(path, lambda tmp: tmp.write_text(text))
    return path
