"""Read an MJCF or URDF robot with MuJoCo's own parser and keep the robot alone.

`read_source` returns an MjSpec ready for the partition: includes and defaults resolved by
MuJoCo, every body, joint and actuator named, the scenery (the world's own geoms, sites, lights,
cameras, and bodies with no actuated joint, such as a ball) dropped together with whatever
refers to it, assets no longer used dropped, names the scene uses freed, asset files referred
to by absolute path, the forward axis turned onto x if asked, and a `home` keyframe.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from morphogen.errors import MorphogenError, Problem

CLEARANCE = 0.01  # m above the floor at which a free-floating robot starts (as built robots do)
SCENE_NAMES = {  # names the scene (morphogen/build/scene.py, terrain.py) gives its own elements
    "texture": {"grid"},
    "material": {"grid"},
    "hfield": {"terrain"},
    "geom": {"floor", "terrain"},
    "light": {"sun"},
    "camera": {"track"},
}
JOINT_TRANSMISSIONS = (int(mujoco.mjtTrn.mjTRN_JOINT), int(mujoco.mjtTrn.mjTRN_JOINTINPARENT))
SCALAR_JOINTS = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))


class RobotImportError(MorphogenError, ValueError):
    """The file cannot be imported (or a --partition file is wrong); carries every problem."""


@dataclass
class Source:
    """A read robot: the prepared spec and what was done to it (for --explain)."""

    path: Path
    fmt: str  # "mjcf" | "urdf"
    mjspec: mujoco.MjSpec
    name: str
    root_body: str
    renames: dict[str, str] = field(default_factory=dict)  # scene-name clashes: old -> new (by kind)
    notes: list[str] = field(default_factory=list)


def read_source(path: str | Path, forward: str = "x") -> Source:
    path = Path(path)
    shown = str(path)
    if not path.is_file():
        raise RobotImportError.single(shown, "", "no such file")
    fmt = "urdf" if path.suffix.lower() == ".urdf" else "mjcf"
    if forward not in TURN_ONTO_X:
        raise RobotImportError.single(
            shown, "", f"--forward must be one of {', '.join(TURN_ONTO_X)}, not {forward!r}"
        )
    try:
        mjspec = mujoco.MjSpec.from_file(str(path))
    except ValueError as err:
        raise RobotImportError.single(shown, "", f"MuJoCo cannot read it: {_first_line(err)}") from None
    notes: list[str] = []
    _name_everything(mjspec)
    if fmt == "urdf":
        _urdf_additions(mjspec, path, notes)
    model = _compile(mjspec, shown)
    actuated = actuated_joints(model, shown)
    robot_top = _robot_top_body(model, actuated, shown)
    _drop_scenery(mjspec, model, robot_top, notes)
    _drop_unused_assets(mjspec, notes)
    _absolute_asset_paths(mjspec, path)
    root = _root_body(model, robot_top)
    if forward != "x":
        _turn_onto_x(mjspec.body(root), TURN_ONTO_X[forward])
        notes.append(
            f"--forward {forward}: the children of {root} turned {TURN_ONTO_X[forward]:+.0f} deg about z, "
            "so its x axis is forward"
        )
    _give_ctrlranges(mjspec, model, actuated, notes)
    model = _compile(mjspec, shown)
    _add_home(mjspec, model, root, notes)
    name = mjspec.modelname if mjspec.modelname not in ("", "MuJoCo Model") else path.stem
    src = Source(path=path, fmt=fmt, mjspec=mjspec, name=name, root_body=root, notes=notes)
    src.renames = _scene_clashes(mjspec)
    return src


def _first_line(err: Exception) -> str:
    lines = [line.strip() for line in str(err).splitlines() if line.strip()]
    return " ".join(lines[:2]).removeprefix("Error: ") if lines else str(err)


def _compile(mjspec: mujoco.MjSpec, shown: str) -> mujoco.MjModel:
    try:
        return mjspec.compile()
    except ValueError as err:
        raise RobotImportError.single(shown, "", f"MuJoCo cannot compile it: {_first_line(err)}") from None


def _name_everything(mjspec: mujoco.MjSpec) -> None:
    """The partition is keyed by name: give unnamed bodies, joints and actuators one."""
    for elements, stem in ((mjspec.bodies, "body"), (mjspec.joints, "joint"), (mjspec.actuators, "actuator")):
        taken = {e.name for e in elements}
        count = 0
        for e in elements:
            if e.name == "" and not (stem == "body" and e is mjspec.worldbody):
                while f"{stem}{count}" in taken:
                    count += 1
                e.name = f"{stem}{count}"
                taken.add(e.name)


def _urdf_additions(mjspec: mujoco.MjSpec, path: Path, notes: list[str]) -> None:
    """URDF has no actuators MuJoCo reads, and its root link is fixed to the world when a link
    named `world` holds it (Gazebo's convention), free-floating otherwise."""
    try:
        links = {link.get("name") for link in ET.parse(path).getroot().iter("link")}
    except ET.ParseError:
        links = set()
    if "world" not in links:
        for body in mjspec.worldbody.bodies:
            if not body.joints:
                body.add_freejoint(name=f"{body.name}/root")
                notes.append(f"URDF: no link 'world' holds {body.name}, so it floats (free joint added)")
    for joint in mjspec.joints:
        if int(joint.type) not in SCALAR_JOINTS:
            continue
        lo, hi = joint.actfrcrange
        limited = hi > lo
        mjspec.add_actuator(
            name=joint.name,
            target=joint.name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
            ctrlrange=[lo, hi] if limited else [-1.0, 1.0],
        )
    notes.append(
        "URDF: a motor on every revolute, continuous and prismatic joint, ctrlrange = the joint's "
        "effort limit (-1..1 where it has none)"
    )


def actuated_joints(model: mujoco.MjModel, shown: str) -> dict[int, int]:
    """{joint id: actuator id} of the joints an actuator drives directly. Raises RobotImportError
    for a model with nothing to control, or joints the partition cannot pair with one actuator."""
    if model.nu == 0:
        raise RobotImportError.single(
            shown,
            "",
            "the model has no actuators, so nothing to control or partition; add <actuator> "
            "elements (e.g. <motor joint=... ctrlrange=...>) for the joints a controller drives",
        )
    by_joint: dict[int, list[int]] = {}
    for a in range(model.nu):
        if model.actuator_trntype[a] in JOINT_TRANSMISSIONS:
            by_joint.setdefault(int(model.actuator_trnid[a, 0]), []).append(a)
    problems = []
    for j, acts in sorted(by_joint.items()):
        jname = model.joint(j).name
        if model.jnt_type[j] not in SCALAR_JOINTS:
            kind = mujoco.mjtJoint(model.jnt_type[j]).name.removeprefix("mjJNT_").lower()
            problems.append(
                f"joint {jname} is a {kind} joint: the partition takes hinge and slide joints only"
            )
        if len(acts) > 1:
            names = ", ".join(model.actuator(a).name for a in acts)
            problems.append(
                f"joint {jname} has {len(acts)} actuators ({names}): the partition pairs each joint with one"
            )
    if not by_joint:
        problems.append(
            f"none of its {model.nu} actuators drives a joint (they drive tendons, sites or bodies): "
            "the partition pairs joints with their actuators"
        )
    if problems:
        raise RobotImportError([Problem(shown, "", p) for p in problems])
    return {j: acts[0] for j, acts in sorted(by_joint.items())}


def _robot_top_body(model: mujoco.MjModel, actuated: dict[int, int], shown: str) -> int:
    """The body below the world whose subtree holds every actuated joint."""
    tops = sorted({_top(model, int(model.jnt_bodyid[j])) for j in actuated})
    if 0 in tops:
        raise RobotImportError.single(shown, "", "an actuated joint sits on the world body")
    if len(tops) > 1:
        names = ", ".join(model.body(b).name for b in tops)
        raise RobotImportError.single(
            shown,
            "",
            f"actuated joints below several bodies of the world ({names}): import one robot at a time",
        )
    return tops[0]


def _top(model: mujoco.MjModel, body: int) -> int:
    while body and model.body_parentid[body] != 0:
        body = int(model.body_parentid[body])
    return body


def _root_body(model: mujoco.MjModel, top: int) -> str:
    """The free-joint body of the robot, or else the robot's body below the world."""
    for b in range(top, model.nbody):
        if b != top and _top(model, b) != top:
            continue
        adr, num = model.body_jntadr[b], model.body_jntnum[b]
        if any(model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE for j in range(adr, adr + num)):
            return model.body(b).name
    return model.body(top).name


# -- scenery -----------------------------------------------------------------------------------
_OBJ_KIND = {
    mujoco.mjtObj.mjOBJ_BODY: "body",
    mujoco.mjtObj.mjOBJ_XBODY: "body",
    mujoco.mjtObj.mjOBJ_GEOM: "geom",
    mujoco.mjtObj.mjOBJ_SITE: "site",
    mujoco.mjtObj.mjOBJ_CAMERA: "camera",
    mujoco.mjtObj.mjOBJ_JOINT: "joint",
    mujoco.mjtObj.mjOBJ_TENDON: "tendon",
    mujoco.mjtObj.mjOBJ_ACTUATOR: "actuator",
}
_TRN_KIND = {
    mujoco.mjtTrn.mjTRN_JOINT: "joint",
    mujoco.mjtTrn.mjTRN_JOINTINPARENT: "joint",
    mujoco.mjtTrn.mjTRN_TENDON: "tendon",
    mujoco.mjtTrn.mjTRN_SITE: "site",
    mujoco.mjtTrn.mjTRN_BODY: "body",
    mujoco.mjtTrn.mjTRN_SLIDERCRANK: "site",
}


def _drop_scenery(mjspec: mujoco.MjSpec, model: mujoco.MjModel, top: int, notes: list[str]) -> None:
    """Remove what is not the robot (the world's geoms, sites, lights, cameras, frames and every
    other body below it), then whatever refers to a removed element, until nothing does."""
    gone: set[tuple[str, str]] = set()
    world = mjspec.worldbody
    robot = model.body(top).name
    dropped_bodies = []
    for body in list(world.bodies):
        if body.name != robot:
            dropped_bodies.append(body.name)
            for b in [body, *body.find_all(mujoco.mjtObj.mjOBJ_BODY)]:
                gone.add(("body", b.name))
            for kind, obj in (("geom", mujoco.mjtObj.mjOBJ_GEOM), ("site", mujoco.mjtObj.mjOBJ_SITE),
                              ("joint", mujoco.mjtObj.mjOBJ_JOINT), ("camera", mujoco.mjtObj.mjOBJ_CAMERA)):  # fmt: skip
                gone.update((kind, e.name) for e in body.find_all(obj))
            mjspec.delete(body)
    counts = {}
    for kind, elements in (("geom", world.geoms), ("site", world.sites), ("camera", world.cameras),
                           ("light", world.lights)):  # fmt: skip
        elements = list(elements)
        counts[kind] = len(elements)
        for e in elements:
            gone.add((kind, e.name))
            mjspec.delete(e)
    gone = {(kind, name) for kind, name in gone if name}  # unnamed: nothing can refer to it
    if any(kind == "joint" for kind, _ in gone) and len(mjspec.keys):
        notes.append(f"{len(mjspec.keys)} keyframes dropped (they hold the dropped bodies' joints too)")
        for key in list(mjspec.keys):
            mjspec.delete(key)
    what = ", ".join(f"{n} {k}s" for k, n in counts.items() if n)
    if dropped_bodies or what:
        bodies = f"bodies {', '.join(dropped_bodies)}; " if dropped_bodies else ""
        notes.append(f"scenery dropped (not the robot): {bodies}the world's {what or 'nothing else'}")
    refs = _drop_references(mjspec, gone)
    if refs:
        notes.append(f"dropped with the scenery (they referred to it): {', '.join(refs)}")


def _drop_references(mjspec: mujoco.MjSpec, gone: set[tuple[str, str]]) -> list[str]:
    dropped: list[str] = []
    changed = True
    while changed:
        changed = False
        for t in list(mjspec.tendons):
            wraps = list(t.path)
            lost = any(w.target is None for w in wraps if w.type != mujoco.mjtWrap.mjWRAP_PULLEY)
            refs = [(_wrap_kind(w), w.target.name) for w in wraps if w.target is not None]
            refs += [("site", _name(w.sidesite)) for w in wraps if w.sidesite]
            if lost or any(x in gone for x in refs):
                gone.add(("tendon", t.name))
                dropped.append(f"tendon {t.name or '(unnamed)'}")
                mjspec.delete(t)
                changed = True
        for a in list(mjspec.actuators):
            kind = _TRN_KIND.get(a.trntype)
            refs = [(kind, _name(a.target)), ("site", _name(a.refsite)), ("site", _name(a.slidersite))]
            if any(x in gone for x in refs):
                gone.add(("actuator", a.name))
                dropped.append(f"actuator {a.name or '(unnamed)'}")
                mjspec.delete(a)
                changed = True
    for s in list(mjspec.sensors):
        refs = [(_OBJ_KIND.get(s.objtype), s.objname), (_OBJ_KIND.get(s.reftype), s.refname)]
        if any(x in gone for x in refs):
            dropped.append(f"sensor {s.name or '(unnamed)'}")
            mjspec.delete(s)
    for p in list(mjspec.pairs):
        if ("geom", p.geomname1) in gone or ("geom", p.geomname2) in gone:
            dropped.append(f"contact pair {p.name or '(unnamed)'}")
            mjspec.delete(p)
    for e in list(mjspec.excludes):
        if ("body", e.bodyname1) in gone or ("body", e.bodyname2) in gone:
            dropped.append(f"contact exclude {e.name or '(unnamed)'}")
            mjspec.delete(e)
    for eq in list(mjspec.equalities):
        kind = {
            mujoco.mjtEq.mjEQ_JOINT: "joint",
            mujoco.mjtEq.mjEQ_TENDON: "tendon",
        }.get(eq.type, _OBJ_KIND.get(eq.objtype, "body"))
        if (kind, eq.name1) in gone or (kind, eq.name2) in gone:
            dropped.append(f"equality {eq.name or '(unnamed)'}")
            mjspec.delete(eq)
    return dropped


def _name(x) -> str:
    return x if isinstance(x, str) else getattr(x, "name", "")


def _wrap_kind(w) -> str:
    return {mujoco.mjtWrap.mjWRAP_JOINT: "joint", mujoco.mjtWrap.mjWRAP_SITE: "site"}.get(w.type, "geom")


def _drop_unused_assets(mjspec: mujoco.MjSpec, notes: list[str]) -> None:
    """Materials, textures, meshes and height fields nothing left uses, and skyboxes (scenery)."""
    holders = [*mjspec.geoms, *mjspec.sites, *mjspec.tendons, *mjspec.skins, *mjspec.flexes]
    materials = {h.material for h in holders if getattr(h, "material", "")}
    meshes = {g.meshname for g in mjspec.geoms if g.meshname}
    hfields = {g.hfieldname for g in mjspec.geoms if g.hfieldname}
    dropped = []
    for m in list(mjspec.materials):
        if m.name not in materials:
            dropped.append(m.name)
            mjspec.delete(m)
    textures = {t for m in mjspec.materials for t in m.textures if t}
    for t in list(mjspec.textures):
        if t.name not in textures or t.type == mujoco.mjtTexture.mjTEXTURE_SKYBOX:
            dropped.append(t.name)
            mjspec.delete(t)
    for group, used in ((mjspec.meshes, meshes), (mjspec.hfields, hfields)):
        for a in list(group):
            if a.name not in used:
                dropped.append(a.name)
                mjspec.delete(a)
    if dropped:
        notes.append(f"unused assets dropped: {', '.join(dropped)}")


def _absolute_asset_paths(mjspec: mujoco.MjSpec, path: Path) -> None:
    """Asset files by absolute path, so the spec compiles from anywhere (the writer copies them)."""
    base = Path(mjspec.modelfiledir or path.parent)
    meshdir, texturedir = mjspec.compiler.meshdir, mjspec.compiler.texturedir
    for group, folder in ((mjspec.meshes, meshdir), (mjspec.hfields, meshdir), (mjspec.skins, meshdir),
                          (mjspec.textures, texturedir)):  # fmt: skip
        for a in group:
            if a.file:
                a.file = str((base / folder / a.file).resolve())
    for t in mjspec.textures:
        if any(t.cubefiles):
            t.cubefiles = [str((base / texturedir / f).resolve()) if f else "" for f in t.cubefiles]
    mjspec.compiler.meshdir = mjspec.compiler.texturedir = ""


# --forward AXIS -> the turn about z (degrees) that puts that axis of the root body onto +x
TURN_ONTO_X = {"x": 0.0, "y": -90.0, "-y": 90.0, "-x": 180.0}


def _turn_onto_x(root: mujoco.MjsBody, degrees: float) -> None:
    """Keep the root body's frame and turn everything in it about z: the robot's forward axis
    becomes the body's +x, and the robot faces world +x (its root joints turn with it)."""
    half = math.radians(degrees) / 2
    quat = np.array([math.cos(half), 0.0, 0.0, math.sin(half)])
    frame = root.add_frame(quat=quat)
    for e in [
        *root.geoms,
        *root.sites,
        *root.joints,
        *root.bodies,
        *root.cameras,
        *root.lights,
        *root.frames,
    ]:
        if e is not frame and e.frame is None:
            e.set_frame(frame)
    if root.explicitinertial:
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, quat)
        rot = rot.reshape(3, 3)
        root.ipos = rot @ np.asarray(root.ipos)
        iquat = np.zeros(4)
        mujoco.mju_mulQuat(iquat, quat, np.asarray(root.iquat, dtype=float))
        root.iquat = iquat
        if not np.isnan(root.fullinertia[0]):
            xx, yy, zz, xy, xz, yz = root.fullinertia
            inertia = rot @ np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]) @ rot.T
            root.fullinertia = inertia[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]]


def _give_ctrlranges(mjspec: mujoco.MjSpec, model: mujoco.MjModel, actuated: dict[int, int], notes) -> None:
    """The env maps actions onto each actuator's ctrlrange: an unlimited one gets [-1, 1]."""
    given = []
    for a in actuated.values():
        if not model.actuator_ctrllimited[a]:
            act = mjspec.actuator(model.actuator(a).name)
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.ctrlrange = [-1.0, 1.0]
            given.append(act.name)
    if given:
        notes.append(
            f"actuators without a ctrlrange given [-1, 1] (the env maps actions onto it): {', '.join(given)}"
        )


def _add_home(mjspec: mujoco.MjSpec, model: mujoco.MjModel, root: str, notes: list[str]) -> None:
    """A `home` keyframe (the env resets to it) unless there is one: qpos0, a free root lifted
    so that its lowest colliding geom is CLEARANCE above the floor (z = 0)."""
    if any(k.name == "home" for k in mjspec.keys):
        return
    qpos = model.qpos0.copy()
    body = model.body(root).id
    adr = model.body_jntadr[body]
    if adr >= 0 and model.jnt_type[adr] == mujoco.mjtJoint.mjJNT_FREE:
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)
        low = _lowest_point(model, data)
        if low is not None:
            qpos[model.jnt_qposadr[adr] + 2] += CLEARANCE - low
            notes.append(
                f"home keyframe: qpos0 with {root} at z {qpos[model.jnt_qposadr[adr] + 2]:.3f} m (feet {CLEARANCE} m up)"
            )
    mjspec.add_key(name="home", qpos=qpos.tolist())


def _lowest_point(model: mujoco.MjModel, data: mujoco.MjData) -> float | None:
    """The lowest z of the geoms that can touch a contype=conaffinity=1 floor (their AABBs)."""
    low = None
    for g in range(model.ngeom):
        if not (model.geom_contype[g] & 1 or model.geom_conaffinity[g] & 1):
            continue
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE:
            continue
        center, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        rot = data.geom_xmat[g].reshape(3, 3)
        z = data.geom_xpos[g, 2] + rot[2] @ center - np.abs(rot[2]) @ half
        low = z if low is None else min(low, z)
    return None if low is None else float(low)


def _scene_clashes(mjspec: mujoco.MjSpec) -> dict[str, str]:
    """Robot elements named like the scene's own: {kind:old -> new name} for the XML pass."""
    groups = {
        "texture": mjspec.textures,
        "material": mjspec.materials,
        "hfield": mjspec.hfields,
        "geom": mjspec.geoms,
        "light": mjspec.lights,
        "camera": mjspec.cameras,
    }
    renames = {}
    for kind, elements in groups.items():
        taken = {e.name for e in elements}
        for e in elements:
            if e.name in SCENE_NAMES[kind]:
                new = f"robot_{e.name}"
                while new in taken:
                    new += "_"
                renames[f"{kind}:{e.name}"] = new
    return renames
