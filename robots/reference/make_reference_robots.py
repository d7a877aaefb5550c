"""The MeMo paper's locomotion robots, in their layout: robots/reference/ref-<robot>/ (robot.xml,
scene.xml, partition.json/.yaml), their trees in robots/reference/trees/, their partitions in
robots/reference/partitions/.

    .venv/bin/python robots/reference/make_reference_robots.py

The layout is the reference code's (`MeganTj/MeMo`, docs/MEMO.md "The robots' module layouts"):
its README's rule sequences decoded into segments with and without legs, each leg's number of
hinges, and its module files (`rl_RoboGrammar/data/hierarchies/FrozenLakeTask/rank_*.json`):
which joints form a module and which modules share a type. Each body joint is one hinge between
consecutive segments, a sideways swing (yaw), as there. The parts are this project's (capsule
segments and legs, motors, the reference's link lengths and radii for the legs): the paper's
robots are RoboGrammar designs simulated in Bullet, whose geometry and actuation this does not
copy. A module there may hold joints of several segments (three body joints, with or without the
next segment's legs), which a tree's partition cannot say (one module per instance), so each robot
is built as a tree and then imported with its partition given by hand (docs/TREES.md, "Modules
of several bodies").
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import yaml

import morphogen
from morphogen.importer import import_robot, write_imported
from morphogen.partition import Partition

HERE = Path(__file__).resolve().parent


class _NoAliases(yaml.SafeDumper):
    """Robot files refuse YAML aliases: write repeated values out."""

    def ignore_aliases(self, data) -> bool:
        return True


def _dump(data: dict) -> str:
    return yaml.dump(data, Dumper=_NoAliases, sort_keys=False)


# Segments root to tail: N without legs, L<k> with a pair of legs of k hinges (README rule sequences).
LAYOUTS = {
    "ref-centipede-6": "L5 N L5 N L5",
    "ref-centipede-12": " ".join(["L5 N"] * 5 + ["L5"]),
    "ref-worm-6": "N N L1 N N L2 N N L2",
    "ref-worm-10": "N N L1" + " N N L2" * 4,
    "ref-hybrid-6": "N N L1 N N L5 N N L5",
    "ref-hybrid-10": "N N L1 N L1 N N L5 N N L5 N N L5",
}
# The module counts of the reference's module files (and of its master widths / 128).
MODULES = {
    "ref-centipede-6": 8, "ref-centipede-12": 17, "ref-worm-6": 3, "ref-worm-10": 5,
    "ref-hybrid-6": 7, "ref-hybrid-10": 11,
}  # fmt: skip

SEGMENT = {"length": 0.12, "radius": 0.045, "gap": 0.02}
BODY_JOINT = {"name": "yaw", "axis": [0, 0, 1], "range": [-30, 30], "gear": 15}


def _hinge(name: str, axis, gear: float) -> dict:
    return {"name": name, "axis": list(axis), "range": [-40, 40], "gear": gear}


YAW, LIFT = (0, 0, 1), (1, 0, 0)  # a leg's swing about the vertical, its lift about the body axis
# Legs as the reference's rules build them: link lengths 0.1 (the 5-hinge leg's first, 0.15) and
# radius 0.025. Its 5-hinge leg is swing, roll, roll, swing, lift; its rules turn the two rolls'
# frames by -90 and +90 degrees about the vertical, which we read as two bends about a horizontal
# axis (lifts here). Our reading of the rules, not a copy of their kinematics.
LEGS = {
    1: [{"name": "link0", "length": 0.1, "radius": 0.025, "pitch": 60, "joints": [_hinge("lift", LIFT, 10)]}],
    2: [
        {"name": "link0", "length": 0.1, "radius": 0.025, "pitch": 10, "joints": [_hinge("swing", YAW, 12)]},
        {"name": "link1", "length": 0.1, "radius": 0.025, "pitch": 60, "joints": [_hinge("lift", LIFT, 10)]},
    ],
    5: [
        {"name": "link0", "length": 0.15, "radius": 0.025, "pitch": 0, "joints": [_hinge("swing", YAW, 12)]},
        {"name": "link1", "length": 0.1, "radius": 0.025, "pitch": 20, "joints": [_hinge("roll0", LIFT, 12)]},
        {"name": "link2", "length": 0.1, "radius": 0.025, "pitch": 40, "joints": [_hinge("roll1", LIFT, 10)]},
        {"name": "link3", "length": 0.1, "radius": 0.025, "pitch": 60, "joints": [_hinge("swing1", YAW, 8)]},
        {"name": "link4", "length": 0.1, "radius": 0.025, "pitch": 60, "joints": [_hinge("lift", LIFT, 8)]},
    ],
}


def leg_joints(hinges: int) -> list[str]:
    """A leg's joint names, proximal to distal (its slots)."""
    return [j["name"] for link in LEGS[hinges] for j in link["joints"]]


def segments(name: str) -> list[int]:
    """Hinges per leg of each segment, root to tail (0: no legs)."""
    return [0 if s == "N" else int(s[1:]) for s in LAYOUTS[name].split()]


def tree(name: str) -> dict:
    """The robot as a module tree (docs/TREES.md): seg0 the free root, seg1... each on the back
    of the one before with one yaw hinge, a mirrored pair of legs on every legged segment."""
    segs = segments(name)
    modules = [
        {"name": f"seg{i}", "use": "segment", "attach": f"seg{i - 1}.back", **SEGMENT, "joints": [BODY_JOINT]}
        for i in range(1, len(segs))
    ]
    for i, hinges in enumerate(segs):
        if hinges:
            modules.append({
                "name": f"seg{i}/left_leg", "use": "leg", "type": f"leg{hinges}", "attach": f"seg{i}.left",
                "mirror": True, "links": LEGS[hinges],
            })  # fmt: skip
    return {
        "name": name,
        "kind": "tree",
        "description": f"The MeMo paper's {name[4:]} in its layout ({LAYOUTS[name]}); robots/reference/make_reference_robots.py",
        "root": {"name": "seg0", "use": "segment", **SEGMENT},
        "modules": modules,
    }


def _leg_module(seg: int, side: str, hinges: int) -> dict:
    return {"name": f"seg{seg}/{side}_leg", "type": f"leg{hinges}", "kind": "leg",
            "joints": [f"seg{seg}/{side}_leg/{j}" for j in leg_joints(hinges)]}  # fmt: skip


def _body_module(name: str, type_: str, segs: list[int], legs_of: int | None = None, hinges: int = 0) -> dict:
    """Body joints of `segs` (slots yaw0, yaw1, ...), then the legs of segment `legs_of`, joint by
    joint, left before right (the reference's order: the body joints, L swing, R swing, L lift...)."""
    joints = [f"seg{s}/yaw" for s in segs]
    slots = [f"yaw{k}" for k in range(len(segs))]
    if legs_of is not None:
        for j in leg_joints(hinges):
            for side in ("left", "right"):
                joints.append(f"seg{legs_of}/{side}_leg/{j}")
                slots.append(f"{side}_{j}")
    return {"name": name, "type": type_, "kind": "body", "joints": joints, "slots": slots}


def partition(name: str) -> list[dict]:
    """The reference's modules (rank_*.json), in our joints' names.

    centipede: each pair of consecutive body joints; each 5-hinge leg.
    worm: a head (the first two body joints and the 1-hinge front legs); then every three body
        joints with the legs of the segment the third one moves.
    hybrid: one head per 1-hinge segment (the two body joints up to it and its legs); every
        three body joints after them; each 5-hinge leg.
    """
    segs = segments(name)
    body = list(range(1, len(segs)))  # seg k's yaw joins it to seg k - 1
    legs = [(i, h) for i, h in enumerate(segs) if h]
    if name.startswith("ref-centipede"):
        mods = [_body_module(f"body{k}", "body2", body[2 * k : 2 * k + 2]) for k in range(len(body) // 2)]
        return mods + [_leg_module(i, side, h) for i, h in legs for side in ("left", "right")]
    heads = [i for i, h in legs if h == 1]
    mods = [_body_module(f"head{k}", "head", [i - 1, i], i, 1) for k, i in enumerate(heads)]
    rest = body[2 * len(heads) :]
    for k in range(0, len(rest), 3):
        group = rest[k : k + 3]
        if name.startswith("ref-worm"):
            mods.append(_body_module(f"body{k // 3}", "worm_unit", group, group[-1], segs[group[-1]]))
        else:
            mods.append(_body_module(f"body{k // 3}", "body3", group))
    if name.startswith("ref-hybrid"):
        mods += [_leg_module(i, side, h) for i, h in legs if h == 5 for side in ("left", "right")]
    return mods


def make(name: str, out: Path) -> Path:
    """Write `name`'s tree and partition files under out/trees, out/partitions, and the robot
    imported with that partition into out/<name>; returns that folder."""
    tree_file, part_file = out / "trees" / f"{name}.yaml", out / "partitions" / f"{name}.yaml"
    for f in (tree_file, part_file):
        f.parent.mkdir(parents=True, exist_ok=True)
    design = tree(name)
    tree_file.write_text(f"# {design['description']}\n" + _dump(design))
    header = (
        f"# The reference's modules of {name[4:]} (rank_*.json of MeganTj/MeMo), in these joints' names\n"
    )
    part_file.write_text(header + _dump({"robot": name, "modules": partition(name)}))
    with tempfile.TemporaryDirectory() as tmp:
        xml = Path(tmp) / f"{name}.xml"
        xml.write_text(morphogen.build_file(tree_file).xml)
        imported = import_robot(xml, partition_file=part_file)
    if len(imported.partition.modules) != MODULES[name]:
        raise SystemExit(
            f"{name}: {len(imported.partition.modules)} modules, the reference has {MODULES[name]}"
        )
    folder = write_imported(imported, out / name)
    _name_the_source(folder / "partition.yaml", name)
    return folder


def _name_the_source(path: Path, name: str) -> None:
    """The importer's header names its source file, here a temporary one: name the recipe."""
    lines = path.read_text().splitlines(keepends=True)
    assert lines[0].startswith("# Partition of") and lines[1].startswith("# Edit it and import again")
    lines[:2] = [
        f"# Partition of {name}: robots/reference/partitions/{name}.yaml, applied by\n",
        f"# robots/reference/make_reference_robots.py to the tree robots/reference/trees/{name}.yaml.\n",
    ]
    path.write_text("".join(lines))


def main() -> None:
    for name in LAYOUTS:
        folder = make(name, HERE)
        part = Partition.load(folder / "partition.json")
        types = sorted({m.type for m in part.modules})
        print(
            f"{name}: {len(part.joints)} joints, {len(part.modules)} modules ({', '.join(types)}) -> {folder}"
        )


if __name__ == "__main__":
    main()
