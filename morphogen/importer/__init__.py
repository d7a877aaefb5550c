"""Import an existing MJCF or URDF robot and partition it into modules automatically.

`import_robot(path)` reads the file with MuJoCo's own parser (`source.py`: includes and
defaults resolved, scenery dropped), finds the modules and their types (`auto.py`) or takes
them from an edited partition.yaml (`user.py`), and returns an `ImportedRobot`: a `BuiltRobot`
without a RobotSpec, so `morphogen.envs.make_env(imported, task=...)` runs it like a built
robot. `write_imported(robot, DIR)` writes robot.xml, scene.xml, partition.json and
partition.yaml (and assets/, the mesh and texture files) into DIR, all or nothing.

Joint names. `Partition.check_against` reads a joint's slot as the last '/'-component of its
name, so modules of one type need joints named `<anything>/<slot>`. A joint whose name does not
end in its slot is renamed `<module>/<slot>` in robot.xml (and wherever the model refers to
it); partition.json holds the new names, partition.yaml the source file's.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import mujoco
import numpy as np

from morphogen.build.assemble import BuiltRobot
from morphogen.errors import Problem
from morphogen.importer.auto import (
    ABS_LENGTH,
    AXIS_TOL,
    REL_TOL,
    Tree,
    assign_types,
    auto_modules,
    compare,
    module_name,
    signature,
    slot_names,
    type_name,
)
from morphogen.importer.source import JOINT_TRANSMISSIONS, RobotImportError, actuated_joints, read_source
from morphogen.importer.user import PlannedModule, read_partition_yaml, write_partition_yaml
from morphogen.output import MARKER
from morphogen.partition import Module, Partition

__all__ = ["RobotImportError", "ImportedRobot", "import_robot", "load_imported", "write_imported"]

ASSET_DIR = "assets"
_ASSET_TAGS = ("mesh", "hfield", "skin", "texture")
_FILE_ATTRS = ("file", "fileright", "fileleft", "fileup", "filedown", "filefront", "fileback")


@dataclass(frozen=True)
class ImportedRobot(BuiltRobot):
    """An imported robot: `spec` is None (there is no RobotSpec); the rest as `BuiltRobot`."""

    robot_name: str = ""
    source: str = ""
    assets: tuple[tuple[str, str], ...] = ()  # (absolute source file, name under assets/)
    partition_yaml: str = ""
    explanation: str = ""

    @property
    def name(self) -> str:
        return self.robot_name

    @property
    def is_claw(self) -> bool:
        return False

    @cached_property
    def xml(self) -> str:
        """robot.xml text, its asset files referred to as assets/<name> (the writer copies them)."""
        text = self.mjspec.to_xml()
        if not self.assets:
            return text
        where = {src: f"{ASSET_DIR}/{name}" for src, name in self.assets}
        root = ET.fromstring(text)
        for el in root.iter():
            if el.tag in _ASSET_TAGS:
                for attr in _FILE_ATTRS:
                    if el.get(attr) in where:
                        el.set(attr, where[el.get(attr)])
        ET.indent(root, space="  ")
        return ET.tostring(root, encoding="unicode") + "\n"


def import_robot(
    path: str | Path, partition_file: str | Path | None = None, forward: str = "x"
) -> ImportedRobot:
    """Read `path` (.xml MJCF or .urdf) and partition it: automatically, or as `partition_file`
    (a partition.yaml) says. `forward`: the robot's forward axis in its root body frame ("y",
    "-y" or "-x" turns it onto x, the locomotion tasks' direction). Raises RobotImportError (a MorphogenError)."""
    shown = str(path)
    src = read_source(path, forward)
    model = src.mjspec.compile()
    actuated = actuated_joints(model, shown)
    tree = Tree.of(model, actuated)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    if partition_file is None:
        planned, types, why = _automatic(tree, data)
        robot_name = src.name
    else:
        override, planned, given = read_partition_yaml(partition_file, model, actuated, tree.segment)
        types = {
            t: s if s is not None else slot_names([_joint_names(model, m) for m in planned if m.type == t])
            for t, s in given.items()
        }
        why = _user_type_notes(tree, data, planned, partition_file)
        robot_name = override or src.name
    blame = str(partition_file) if partition_file is not None else shown
    renames = _joint_renames(model, planned, types, blame)
    final = _rewritten(src.mjspec, renames, src.renames, shown)
    final_model = final.compile()
    _check_same_model(model, final_model, shown)
    partition = Partition(
        robot=robot_name,
        root_body=src.root_body,
        types={t: tuple(types[t]) for t in dict.fromkeys(m.type for m in planned)},
        modules=tuple(
            Module(
                name=m.name,
                type=m.type,
                joints=tuple(renames.get(n, n) for n in _joint_names(model, m)),
                actuators=tuple(model.actuator(actuated[j]).name for j in m.joints),
                bodies=tuple(model.body(b).name for b in m.bodies),
                kind=m.kind,
            )
            for m in planned
        ),
    )
    _check_partition(partition, final, final_model, blame)
    unpartitioned = [
        model.actuator(a).name
        for a in range(model.nu)
        if model.actuator_trntype[a] not in JOINT_TRANSMISSIONS
    ]
    robot = ImportedRobot(
        spec=None,
        mjspec=final,
        partition=partition,
        robot_name=robot_name,
        source=shown,
        assets=_assets(final),
        partition_yaml=write_partition_yaml(robot_name, shown, planned, types, model, unpartitioned),
        explanation=_explain(src, model, tree, planned, types, why, unpartitioned, renames, partition_file),
    )
    robot.__dict__["model"] = final_model
    return robot


def load_imported(folder: str | Path) -> ImportedRobot:
    """The robot a `morphogen import` folder holds: its robot.xml with its partition.json (the
    partition as imported, or as `--partition` corrected it; to change it, import again)."""
    folder = Path(folder)
    xml, part = folder / "robot.xml", folder / MARKER
    for f in (xml, part):
        if not f.is_file():
            raise RobotImportError.single(
                str(folder), "", f"no {f.name}: not a folder written by `morphogen import`"
            )
    try:
        partition = Partition.load(part)
    except ValueError as err:
        raise RobotImportError.single(str(part), "", str(err)) from None
    mjspec = mujoco.MjSpec.from_file(str(xml))
    model = mjspec.compile()
    _check_partition(partition, mjspec, model, str(part))
    robot = ImportedRobot(
        spec=None,
        mjspec=mjspec,
        partition=partition,
        robot_name=partition.robot,
        source=str(xml),
        partition_yaml=(folder / "partition.yaml").read_text()
        if (folder / "partition.yaml").is_file()
        else "",
    )
    robot.__dict__["model"] = model
    return robot


def write_imported(robot: ImportedRobot, out_dir: str | Path) -> Path:
    from morphogen.importer.write import write_imported as write

    return write(robot, out_dir)


# -- the automatic partition -------------------------------------------------------------------
def _automatic(tree: Tree, data: mujoco.MjData):
    model = tree.model
    found = auto_modules(tree, data)
    taken: set[str] = set()
    for mod in found:
        joints = [model.joint(j).name for j in mod.joints]
        first = model.body(mod.chain[0]).name
        name = module_name(joints, first)
        if name in taken:
            name = first
        base, k = name, 2
        while name in taken:
            name, k = f"{base}_{k}", k + 1
        mod.name = name
        taken.add(name)
    choices = assign_types(found)
    provisional = list(dict.fromkeys(m.type for m in found))
    names: dict[str, str] = {}
    for p in provisional:
        members = [m for m in found if m.type == p]
        last = [m.name.rsplit("/", 1)[-1] for m in members]
        names[p] = type_name(last, members[0].kind, set(names.values()))
    for mod in found:
        mod.type = names[mod.type]
    for c in choices:
        c.type = names[c.type]
        c.against = [(names[t], first, result) for t, first, result in c.against]
    planned = [PlannedModule(m.name, m.type, m.kind, m.joints, m.bodies) for m in found]
    types = {
        t: slot_names([_joint_names(model, m) for m in planned if m.type == t])
        for t in dict.fromkeys(names.values())
    }
    lines = []
    for c in choices:
        for t, first, result in c.against:
            if result.same:
                lines.append(f"{c.module}: type {t}, same as {first} ({result.transform})")
            else:
                lines.append(f"{c.module}: not type {t} ({first}): {result.field}: {result.detail}")
        if not any(r.same for _, _, r in c.against):
            lines.append(f"{c.module}: new type {c.type}")
    return planned, types, lines


def _user_type_notes(tree, data, planned: list[PlannedModule], partition_file) -> list[str]:
    """For a user partition: whether each module's signature agrees with its type's first."""
    lines = [f"types as {partition_file} gives them; their signatures compared for information:"]
    first: dict[str, tuple[PlannedModule, object]] = {}
    for m in planned:
        chain = list(dict.fromkeys(int(tree.model.jnt_bodyid[j]) for j in m.joints))
        sig = signature(tree, data, chain, m.joints)
        if m.type not in first:
            first[m.type] = (m, sig)
            lines.append(f"{m.name}: type {m.type} (first of its type)")
            continue
        m0, sig0 = first[m.type]
        result = compare(sig0, sig)
        if result.same:
            lines.append(f"{m.name}: type {m.type}, signature agrees with {m0.name} ({result.transform})")
        else:
            lines.append(
                f"{m.name}: type {m.type}, but its signature differs from {m0.name}'s: {result.field}: {result.detail}"
            )
    return lines


def _joint_names(model: mujoco.MjModel, m: PlannedModule) -> list[str]:
    return [model.joint(j).name for j in m.joints]


def _joint_renames(model, planned: list[PlannedModule], types, blame: str) -> dict[str, str]:
    """{old: new} for the joints whose name does not end in their slot: `<module>/<slot>`."""
    renames = {}
    for m in planned:
        for name, slot in zip(_joint_names(model, m), types[m.type], strict=True):
            if name.rsplit("/", 1)[-1] != slot:
                renames[name] = f"{m.name}/{slot}"
    kept = {model.joint(j).name for j in range(model.njnt)} - set(renames)
    clash = sorted(new for new in renames.values() if new in kept)
    if clash or len(set(renames.values())) != len(renames):
        raise RobotImportError.single(
            blame,
            "modules",
            f"joints renamed <module>/<slot> would clash with other joints: {clash or renames}",
        )
    return renames


# -- writing the renamed spec ------------------------------------------------------------------
_JOINT_REFS = ("joint", "joint1", "joint2", "jointinparent")
_CLASH_REFS = {
    "material": ("material",),
    "texture": ("texture",),
    "hfield": ("hfield",),
    "geom": ("geom", "geom1", "geom2"),
}
_DECLARED = {
    "material": "material",
    "texture": "texture",
    "hfield": "hfield",
    "geom": "geom",
    "light": "light",
    "camera": "camera",
}


def _rewritten(
    mjspec: mujoco.MjSpec, joints: dict[str, str], clashes: dict[str, str], shown: str
) -> mujoco.MjSpec:
    """The spec through MJCF text with joints (and elements named like the scene's) renamed,
    every reference to them too; a plain round trip when nothing is renamed."""
    text = mjspec.to_xml()
    if joints or clashes:
        root = ET.fromstring(text)
        world = root.find("worldbody")
        in_world = set(world.iter()) if world is not None else set()
        by_kind: dict[str, dict[str, str]] = {}
        for key, new in clashes.items():
            kind, old = key.split(":", 1)
            by_kind.setdefault(kind, {})[old] = new
        asset = root.find("asset")
        in_asset = set(asset.iter()) if asset is not None else set()
        for el in root.iter():
            if el.tag in ("joint", "freejoint") and el in in_world and el.get("name") in joints:
                el.set("name", joints[el.get("name")])
            kind = _DECLARED.get(el.tag)
            declared = kind and (
                el in in_asset if kind in ("material", "texture", "hfield") else el in in_world
            )
            if declared and el.get("name") in by_kind.get(kind, {}):
                el.set("name", by_kind[kind][el.get("name")])
            for attr in _JOINT_REFS:
                if el.get(attr) in joints:
                    el.set(attr, joints[el.get(attr)])
            for kind, attrs in _CLASH_REFS.items():
                for attr in attrs:
                    if el.get(attr) in by_kind.get(kind, {}):
                        el.set(attr, by_kind[kind][el.get(attr)])
            for typ, obj in (("objtype", "objname"), ("reftype", "refname")):
                if el.get(typ) == "joint" and el.get(obj) in joints:
                    el.set(obj, joints[el.get(obj)])
                elif el.get(typ) == "geom" and el.get(obj) in by_kind.get("geom", {}):
                    el.set(obj, by_kind["geom"][el.get(obj)])
        text = ET.tostring(root, encoding="unicode")
    try:
        return mujoco.MjSpec.from_string(text)
    except ValueError as err:
        raise RobotImportError.single(
            shown, "", f"the robot written back as MJCF does not load: {err}"
        ) from None


def _check_same_model(a: mujoco.MjModel, b: mujoco.MjModel, shown: str) -> None:
    """The rewritten spec must compile to the model the partition was made for."""
    sizes = ("nq", "nv", "nu", "nbody", "njnt", "ngeom", "ntendon", "neq")
    differ = [f"{s} {getattr(a, s)} != {getattr(b, s)}" for s in sizes if getattr(a, s) != getattr(b, s)]
    for field in ("jnt_range", "body_mass", "actuator_ctrlrange", "jnt_axis", "body_pos"):
        if not np.allclose(getattr(a, field), getattr(b, field), atol=1e-6):
            differ.append(field)
    if differ:
        raise RobotImportError.single(
            shown, "", f"the robot written back as MJCF differs: {', '.join(differ)}"
        )


def _check_partition(partition: Partition, mjspec: mujoco.MjSpec, model: mujoco.MjModel, blame: str) -> None:
    """Partition.check_against, on a model of the joint actuators only when there are others
    (check_against reads every actuator's transmission as a joint)."""
    if any(model.actuator_trntype[a] not in JOINT_TRANSMISSIONS for a in range(model.nu)):
        copy = mjspec.copy()
        gone = set()
        for act in list(copy.actuators):
            if int(act.trntype) not in JOINT_TRANSMISSIONS:
                gone.add(act.name)
                copy.delete(act)
        for s in list(copy.sensors):
            if s.objtype == mujoco.mjtObj.mjOBJ_ACTUATOR and s.objname in gone:
                copy.delete(s)
        model = copy.compile()
    try:
        partition.check_against(model)
    except ValueError as err:
        raise RobotImportError([Problem(blame, "modules", str(err))]) from None


def _assets(mjspec: mujoco.MjSpec) -> tuple[tuple[str, str], ...]:
    files = []
    for group in (mjspec.meshes, mjspec.hfields, mjspec.skins, mjspec.textures):
        for a in group:
            files += [a.file] if a.file else []
    for t in mjspec.textures:
        files += [f for f in t.cubefiles if f]
    out, taken = [], set()
    for f in dict.fromkeys(files):
        base = Path(f).name
        name, k = base, 2
        while name in taken:
            name, k = f"{k}_{base}", k + 1
        taken.add(name)
        out.append((f, name))
    return tuple(out)


# -- --explain ---------------------------------------------------------------------------------
def _explain(src, model, tree: Tree, planned, types, why, unpartitioned, renames, partition_file) -> str:
    lines = [
        f"{src.name}: {src.fmt.upper()} {src.path}",
        f"  {model.nbody - 1} bodies, {model.njnt} joints, {model.nu} actuators; root body {src.root_body}",
    ]
    lines += [f"  {note}" for note in src.notes]
    first_of = {m.bodies[0] if not m.joints else int(model.jnt_bodyid[m.joints[0]]): m for m in planned}
    lines.append("tree (* = actuated: its own actuator drives it; <- module: where a module starts):")
    top = model.body(src.root_body).id
    while model.body_parentid[top] != 0:
        top = int(model.body_parentid[top])

    def walk(b: int, depth: int) -> None:
        joints = []
        for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
            kind = mujoco.mjtJoint(model.jnt_type[j]).name.removeprefix("mjJNT_").lower()
            joints.append(
                f"{model.joint(j).name}{'*' if j in tree.actuated else ''}"
                + (" (free)" if kind == "free" else "")
            )
        tag = f"  <- module {first_of[b].name} (type {first_of[b].type})" if b in first_of else ""
        lines.append(
            f"  {'  ' * depth}{model.body(b).name}  [{', '.join(joints)}]{tag}"
            if joints
            else f"  {'  ' * depth}{model.body(b).name}{tag}"
        )
        for c in range(b + 1, model.nbody):
            if model.body_parentid[c] == b:
                walk(c, depth + 1)

    walk(top, 0)
    if unpartitioned:
        lines.append(
            f"not in the partition ({len(unpartitioned)} actuators drive tendons, sites or bodies, not a joint): {', '.join(unpartitioned)}"
        )
    source = f"from {partition_file}" if partition_file else "automatic"
    lines.append(f"modules ({len(planned)}, {source}):")
    for m in planned:
        joints = [model.joint(j).name for j in m.joints]
        lines.append(
            f"  {m.name}  type {m.type}  kind {m.kind}  joints {joints}  slots {list(types[m.type])}"
        )
    lines.append(
        f"types ({len(types)}): " + ", ".join(f"{t} x{sum(m.type == t for m in planned)}" for t in types)
    )
    lines.append(
        f"why (tolerances: {REL_TOL:.0%} relative on masses, lengths, link vectors, gains and ranges, "
        f"+{ABS_LENGTH * 1000:g} mm; axes within {AXIS_TOL}):"
    )
    lines += [f"  {line}" for line in why]
    if renames:
        lines.append(
            f"joints renamed <module>/<slot> in robot.xml ({len(renames)}): "
            + ", ".join(f"{a} -> {b}" for a, b in renames.items())
        )
    return "\n".join(lines) + "\n"
