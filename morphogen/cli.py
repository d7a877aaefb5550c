"""`morphogen` command line: build, validate, diff, view. Parses arguments, calls the library.

Errors in specs or builds print one line per problem (`file: field: message`) and exit 2.
"""

from __future__ import annotations

import os
import sys
from enum import Enum
from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table

from morphogen import build_file
from morphogen.build import BuiltRobot
from morphogen.build.check import simulation_problems
from morphogen.errors import BuildError, MorphogenError, Problem
from morphogen.output import Extras, write_robot
from morphogen.report import diff, summarize

EXIT_INVALID = 2  # a spec or build problem (typer uses 2 for usage errors too)

ALLOW_OUTSIDE = typer.Option(
    False,
    "--allow-outside",
    help="Let `extends:` name files outside the folder of the file that writes it (trusted files only)",
)

app = typer.Typer(add_completion=False, no_args_is_help=True, help=__doc__)
# Piped output gets 120 columns rather than rich's 80, so tables stay readable in logs.
out = Console(highlight=False, width=None if sys.stdout.isatty() else 120)


def _report(problems: list[Problem]) -> None:
    """One problem per line on stderr, never wrapped, so each line can be grepped whole."""
    for problem in problems:
        print(str(problem), file=sys.stderr)


def _load(path: Path, check: bool, allow_outside: bool = False) -> BuiltRobot:
    """build_file, plus (if `check`) a short random-control run that must stay warning-free."""
    robot = build_file(path, allow_outside=allow_outside)
    if check:
        found = simulation_problems(robot)
        if found:
            raise BuildError([Problem(str(path), "", f"unstable in simulation: {p}") for p in found])
    return robot


@app.command("build")
def build_cmd(
    robots: list[Path] = typer.Argument(..., help="Robot YAML files, e.g. robots/*.yaml"),
    out_dir: Path = typer.Option(Path("out"), "--out", "-o", help="Writes OUT/<robot name>/"),
    urdf: bool = typer.Option(False, "--urdf", help="Also write robot.urdf (yourdfpy)"),
    mesh: bool = typer.Option(False, "--mesh", help="Also write robot.glb, the rest pose (trimesh)"),
    render: bool = typer.Option(False, "--render", help="Also write robot.png, an offscreen thumbnail"),
    check: bool = typer.Option(True, help="Simulate 1 s of random control and refuse unstable designs"),
    allow_outside: bool = ALLOW_OUTSIDE,
) -> None:
    """Build robots and write robot.xml, scene.xml, partition.json and spec.yaml for each."""
    extras = Extras(urdf=urdf, mesh=mesh, render=render)

    def build_and_write(path: Path):
        robot = _load(path, check, allow_outside)
        return robot, write_robot(robot, out_dir, extras)

    _for_each_robot(robots, build_and_write)


def _for_each_robot(paths: list[Path], make) -> None:
    """`make(path) -> (robot, folder or None)` for every path; every failure reported, then one
    summary table of what succeeded, and a non-zero exit if anything failed."""
    built, failed = [], False
    for path in paths:
        try:
            built.append(make(path))
        except MorphogenError as error:
            _report(error.problems)
            failed = True
    if built:
        out.print(_summary_table(built))
    if failed:
        raise typer.Exit(EXIT_INVALID)


@app.command()
def validate(
    files: list[Path] = typer.Argument(..., help="Robot YAML files"),
    check: bool = typer.Option(True, help="Also simulate 1 s of random control"),
    allow_outside: bool = ALLOW_OUTSIDE,
) -> None:
    """Check robot files (schema, extends, module types, MuJoCo compile); report every problem."""
    problems: list[Problem] = []
    for path in files:
        try:
            _load(path, check, allow_outside)
            out.print(f"ok  {path}")
        except MorphogenError as error:
            problems += error.problems
    _report(problems)
    if problems:
        raise typer.Exit(EXIT_INVALID)


@app.command()
def summary(
    robots: list[Path] = typer.Argument(..., help="Robot YAML files"), allow_outside: bool = ALLOW_OUTSIDE
) -> None:
    """Build robots in memory (nothing written) and print a summary of each."""
    _for_each_robot(robots, lambda path: (build_file(path, allow_outside=allow_outside), None))


@app.command("diff")
def diff_cmd(
    a: Path = typer.Argument(..., help="First robot YAML"),
    b: Path = typer.Argument(..., help="Second"),
    allow_outside: bool = ALLOW_OUTSIDE,
) -> None:
    """Which module types two designs share (so which controllers transfer) and what differs."""
    try:
        result = diff(build_file(a, allow_outside=allow_outside), build_file(b, allow_outside=allow_outside))
    except MorphogenError as error:
        _report(error.problems)
        raise typer.Exit(EXIT_INVALID) from None
    table = Table(title=f"module types: {result.a} vs {result.b}")
    for column in ("type", result.a, result.b, "transfer"):
        table.add_column(column)
    for type_name, (n_a, n_b) in result.counts.items():
        table.add_row(type_name, str(n_a), str(n_b), _transfer_note(result, type_name))
    out.print(table)
    for field, (value_a, value_b) in result.fields.items():
        out.print(f"{field}: {_brief(value_a, result.a)} -> {_brief(value_b, result.b)}", markup=False)
    if not result.fields:
        out.print("the specs are identical")


def _brief(value, robot: str) -> str:
    """A field's value in one line: a mapping as {...}, a list of mappings (a tree's modules) by
    its entries' names; `morphogen build` writes the whole resolved spec (spec.yaml)."""
    if value is None:
        return f"(not in {robot})"
    if isinstance(value, dict):
        return "{...}"
    if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        names = [str(v.get("name", "?")) for v in value]
        return f"[{len(value)} entr{'y' if len(value) == 1 else 'ies'}: {', '.join(names)}]"
    return repr(value)


def _transfer_note(result, type_name: str) -> str:
    if type_name in result.transferable:
        return "yes (same joint slots)"
    if type_name in result.incompatible:
        slots_a, slots_b = result.incompatible[type_name]
        return f"no: slots {list(slots_a)} vs {list(slots_b)}"
    return f"only in {result.a if type_name in result.only_a else result.b}"


@app.command()
def view(
    robot: Path = typer.Argument(..., help="Robot YAML file"), allow_outside: bool = ALLOW_OUTSIDE
) -> None:
    """Open MuJoCo's interactive viewer on the robot's scene (needs a display)."""
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        print(
            "no display (DISPLAY / WAYLAND_DISPLAY unset): cannot open the viewer; try `morphogen build --render`",
            file=sys.stderr,
        )
        raise typer.Exit(1)
    try:
        built = build_file(robot, allow_outside=allow_outside)
    except MorphogenError as error:
        _report(error.problems)
        raise typer.Exit(EXIT_INVALID) from None
    import mujoco.viewer

    from morphogen.build import build_scene

    model = build_scene(built)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.viewer.launch(model, data)


class Forward(str, Enum):
    x = "x"
    y = "y"
    minus_x = "-x"
    minus_y = "-y"


@app.command("import")
def import_cmd(
    robot: Path = typer.Argument(..., help="An existing robot: MJCF (.xml) or URDF (.urdf)"),
    out_dir: Path = typer.Option(
        ..., "--out", "-o", help="Writes robot.xml, scene.xml, partition.json, partition.yaml into DIR"
    ),
    partition: Path | None = typer.Option(
        None,
        "--partition",
        help="A partition.yaml (an earlier import's, edited) to use instead of the automatic one",
    ),
    explain: bool = typer.Option(
        False, "--explain", help="Print the tree, the modules and why modules share a type or not"
    ),
    forward: Forward = typer.Option(
        Forward.x,
        "--forward",
        help="The robot's forward axis in its root body frame (y, -y, -x: turned onto x)",
    ),
) -> None:
    """Import an MJCF or URDF robot, partitioned into typed modules automatically (see docs/IMPORT.md)."""
    from morphogen.importer import import_robot, write_imported

    try:
        imported = import_robot(robot, partition_file=partition, forward=forward.value)
        if explain:
            print(imported.explanation, end="")
        folder = write_imported(imported, out_dir)
    except MorphogenError as error:
        _report(error.problems)
        raise typer.Exit(EXIT_INVALID) from None
    p = imported.partition
    types = ", ".join(f"{t} x{len(p.modules_of_type(t))}" for t in p.types)
    print(f"{imported.name}: {len(p.modules)} modules ({types}), {len(p.joints)} joints -> {folder}")


@app.command()
def gallery(
    robots: list[Path] = typer.Argument(
        None, help="Robot YAML files or import folders (default: robots/*.yaml and robots/imported/*/)"
    ),
    out_dir: Path = typer.Option(
        Path("docs/gallery"), "--out", "-o", help="Writes OUT/<name>.png, OUT/README.md"
    ),
    allow_outside: bool = ALLOW_OUTSIDE,
) -> None:
    """Build robots, render a small thumbnail of each and write a README.md table of them."""
    from morphogen.export.gallery import (
        GL_HINT,
        NoOffscreenGL,
        offscreen_gl_error,
        write_gallery_readme,
        write_thumbnail,
    )
    from morphogen.importer import load_imported

    paths = robots or [
        *sorted(Path("robots").glob("*.yaml")),
        *sorted(p.parent for p in Path("robots/imported").glob("*/partition.json")),
    ]
    if not paths:
        print("no robots given and no robots/*.yaml here", file=sys.stderr)
        raise typer.Exit(EXIT_INVALID)
    gl_error = offscreen_gl_error()
    if gl_error is not None:
        print(f"no offscreen OpenGL context ({gl_error}): {GL_HINT}", file=sys.stderr)
        raise typer.Exit(1)
    out_dir.mkdir(parents=True, exist_ok=True)
    shown: list[BuiltRobot] = []
    failed = False
    for path in paths:
        try:
            robot = load_imported(path) if path.is_dir() else build_file(path, allow_outside=allow_outside)
        except MorphogenError as error:
            _report(error.problems)
            failed = True
            continue
        try:
            png = write_thumbnail(robot, out_dir)
        except NoOffscreenGL as error:
            print(f"no offscreen OpenGL context ({error}): {GL_HINT}", file=sys.stderr)
            raise typer.Exit(1) from None
        shown.append(robot)
        out.print(f"{robot.name}: {png} ({png.stat().st_size // 1024} KB)", markup=False)
    if shown:
        out.print(f"table: {write_gallery_readme(shown, out_dir)}", markup=False)
    if failed:
        raise typer.Exit(EXIT_INVALID)


def _summary_table(built: list[tuple[BuiltRobot, Path | None]]) -> Table:
    table = Table(title="robots")
    for column in ("robot", "kind", "modules per type", "joints", "actuators", "mass (kg)", "written to"):
        table.add_column(column)
    for robot, folder in built:
        s = summarize(robot)
        modules = ", ".join(f"{t} x{n}" for t, n in s.modules.items())
        table.add_row(
            s.name, s.kind, modules, str(s.joints), str(s.actuators), f"{s.mass:.2f}", str(folder or "-")
        )
    return table


if __name__ == "__main__":
    app()
