"""Build speed: the morphogen path vs bare MjSpec vs dm_control.mjcf, for centipede-6/-12/-24.

    .venv/bin/python benchmarks/build_speed.py [--repeats 50]

(a) morphogen: load_robot (YAML + extends + pydantic) + build (MjSpec, compile, partition check).
(b) bare MjSpec: the same bodies, geoms, joints and actuators written directly, then compile.
(c) dm_control.mjcf: the same model as an mjcf.RootElement, then Physics (compile).
(b) and (c) write the same model as (a), options included: the robot spec's timestep, the
implicitfast integrator, morphogen's Jacobian rule (sparse from SPARSE_FROM_DOFS = 32 dofs,
dense below), the "home" keyframe, geom order and colours. Before timing, every numeric field
of the three compiled models is checked equal (sizes, opt.timestep/jacobian/integrator,
qpos0, key_qpos, bodies, inertias, geoms, joints, actuators, ...), names aside (dm_control's
use '_' for '/'); a difference stops the benchmark.
Each time is the median of `--repeats` runs; ratios are against (b). Target: (a)/(b) <= 2 for
centipede-12. The `+xml` column adds BuiltRobot.xml (lazy, so only paid by who writes files).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # dm_control tries GLFW at import otherwise, and warns

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from dm_control import mjcf  # noqa: E402

from morphogen import build, load_robot  # noqa: E402
from morphogen.build.context import KIND_COLOURS  # noqa: E402
from morphogen.spec.robots import SPARSE_FROM_DOFS  # noqa: E402

ROBOTS = Path(__file__).resolve().parents[1] / "robots"
SEG_LEN, SEG_R, GAP, SEG_RHO = 0.2, 0.05, 0.04, 600.0
HEAD_R, HEAD_RHO, LEG_RHO = 0.06, 400.0, 1000.0
# (link, length, radius, pitch deg, [(joint, axis, range deg, gear)])
LEG = [
    (
        "thigh",
        0.16,
        0.03,
        15.0,
        [("hip_yaw", (0, 0, 1), (-35, 35), 12), ("hip_pitch", (1, 0, 0), (-30, 40), 12)],
    ),
    ("shin", 0.2, 0.025, 70.0, [("knee", (1, 0, 0), (-40, 40), 10)]),
]
SEG_JOINTS = [("yaw", (0, 0, 1), (-30, 30), 15), ("pitch", (0, 1, 0), (-20, 20), 15)]
HEIGHT = 0.16 * math.sin(math.radians(15)) + 0.2 * math.sin(math.radians(70)) + 0.025 + 0.01


def _leg_end(length, pitch, side):
    p = math.radians(pitch)
    return [0.0, side * math.cos(p) * length, -math.sin(p) * length]


def _mirror(axis, side):
    return axis if side > 0 else (-axis[0], axis[1], -axis[2])


@dataclass(frozen=True)
class Physics:
    """The model options the robot spec sets (its `physics:`), resolved as morphogen resolves them."""

    timestep: float
    jacobian: str  # "dense" | "sparse"

    @classmethod
    def of(cls, path: Path, segments: int) -> Physics:
        physics = load_robot(path).physics
        choice = physics.jacobian
        if choice == "auto":  # morphogen.build.assemble._set_jacobian's rule
            choice = "sparse" if _nv(segments) >= SPARSE_FROM_DOFS else "dense"
        return cls(physics.timestep, choice)


def _nv(segments: int) -> int:
    """Degrees of freedom of the centipede: free root, segment joints, two legs per segment."""
    leg = sum(len(joints) for *_, joints in LEG)
    return 6 + len(SEG_JOINTS) * (segments - 1) + 2 * leg * segments


def _home_qpos(segments: int) -> list[float]:
    """The "home" key: root at HEIGHT, upright; every joint at 0 (inside each range)."""
    return [0.0, 0.0, HEIGHT, 1.0, 0.0, 0.0, 0.0] + [0.0] * (_nv(segments) - 6)


def bare_mjspec(segments: int, physics: Physics) -> mujoco.MjModel:
    """The centipede written straight onto an MjSpec (no specs, no partition), compiled."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    spec.option.timestep = physics.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.jacobian = (
        mujoco.mjtJacobian.mjJAC_SPARSE if physics.jacobian == "sparse" else mujoco.mjtJacobian.mjJAC_DENSE
    )
    parent, pos = spec.worldbody, [0, 0, HEIGHT]
    for i in range(segments):
        body = parent.add_body(name=f"seg{i}", pos=pos)
        if i == 0:
            body.add_freejoint(name="seg0/root")
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[SEG_LEN / 2, 0, 0, -SEG_LEN / 2, 0, 0],
            size=[SEG_R, 0, 0],
            density=SEG_RHO,
            conaffinity=0,
            rgba=KIND_COLOURS["segment"],
        )
        if i == 0:
            body.add_geom(
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[HEAD_R, 0, 0],
                density=HEAD_RHO,
                pos=[SEG_LEN / 2 + SEG_R + 0.6 * HEAD_R, 0, 0],
                conaffinity=0,
                rgba=KIND_COLOURS["head"],
            )
        if i > 0:
            for name, axis, rng, gear in SEG_JOINTS:
                _bare_joint(
                    spec, body, f"seg{i}/{name}", axis, rng, gear, [SEG_LEN / 2 + SEG_R + GAP / 2, 0, 0]
                )
        for side, label in ((1, "left"), (-1, "right")):
            link_parent, link_pos = body, [0, side * SEG_R, 0]
            for link, length, radius, pitch, joints in LEG:
                leg = link_parent.add_body(name=f"seg{i}/{label}_leg/{link}", pos=link_pos)
                for name, axis, rng, gear in joints:
                    _bare_joint(
                        spec, leg, f"seg{i}/{label}_leg/{name}", _mirror(axis, side), rng, gear, [0, 0, 0]
                    )
                end = _leg_end(length, pitch, side)
                leg.add_geom(
                    type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                    fromto=[0, 0, 0, *end],
                    size=[radius, 0, 0],
                    density=LEG_RHO,
                    conaffinity=0,
                    rgba=KIND_COLOURS["leg"],
                )
                link_parent, link_pos = leg, end
        parent, pos = body, [-(SEG_LEN + 2 * SEG_R + GAP), 0, 0]
    spec.add_key(name="home", qpos=_home_qpos(segments))
    return spec.compile()


def _bare_joint(spec, body, name, axis, rng, gear, pos):
    body.add_joint(
        name=name,
        axis=list(axis),
        pos=pos,
        range=[math.radians(r) for r in rng],
        limited=mujoco.mjtLimited.mjLIMITED_TRUE,
        damping=0.5,
        armature=0.01,
    )
    act = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
    act.gear = [gear, 0, 0, 0, 0, 0]
    act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    act.ctrlrange = [-1, 1]


def dm_control_mjcf(segments: int, physics: Physics) -> mujoco.MjModel:
    """The same centipede as an mjcf.RootElement, compiled through mjcf.Physics."""
    root = mjcf.RootElement()
    root.compiler.angle = "radian"
    root.option.timestep = physics.timestep
    root.option.integrator = "implicitfast"
    root.option.jacobian = physics.jacobian
    parent, pos = root.worldbody, [0, 0, HEIGHT]
    for i in range(segments):
        body = parent.add("body", name=f"seg{i}", pos=pos)
        if i == 0:
            body.add("freejoint", name="seg0_root")
        body.add(
            "geom",
            type="capsule",
            fromto=[SEG_LEN / 2, 0, 0, -SEG_LEN / 2, 0, 0],
            size=[SEG_R],
            density=SEG_RHO,
            conaffinity=0,
            rgba=KIND_COLOURS["segment"],
        )
        if i == 0:
            body.add(
                "geom",
                type="sphere",
                size=[HEAD_R],
                density=HEAD_RHO,
                pos=[SEG_LEN / 2 + SEG_R + 0.6 * HEAD_R, 0, 0],
                conaffinity=0,
                rgba=KIND_COLOURS["head"],
            )
        if i > 0:
            for name, axis, rng, gear in SEG_JOINTS:
                _mjcf_joint(
                    root, body, f"seg{i}_{name}", axis, rng, gear, [SEG_LEN / 2 + SEG_R + GAP / 2, 0, 0]
                )
        for side, label in ((1, "left"), (-1, "right")):
            link_parent, link_pos = body, [0, side * SEG_R, 0]
            for link, length, radius, pitch, joints in LEG:
                leg = link_parent.add("body", name=f"seg{i}_{label}_leg_{link}", pos=link_pos)
                for name, axis, rng, gear in joints:
                    _mjcf_joint(
                        root, leg, f"seg{i}_{label}_leg_{name}", _mirror(axis, side), rng, gear, [0, 0, 0]
                    )
                end = _leg_end(length, pitch, side)
                leg.add(
                    "geom",
                    type="capsule",
                    fromto=[0, 0, 0, *end],
                    size=[radius],
                    density=LEG_RHO,
                    conaffinity=0,
                    rgba=KIND_COLOURS["leg"],
                )
                link_parent, link_pos = leg, end
        parent, pos = body, [-(SEG_LEN + 2 * SEG_R + GAP), 0, 0]
    root.keyframe.add("key", name="home", qpos=_home_qpos(segments))
    return mjcf.Physics.from_mjcf_model(root).model._model


def _mjcf_joint(root, body, name, axis, rng, gear, pos):
    # mjcf reserves '/' for attachment scopes, hence '_' in these names.
    joint = body.add(
        "joint",
        name=name,
        axis=list(axis),
        pos=pos,
        range=[math.radians(r) for r in rng],
        limited=True,
        damping=0.5,
        armature=0.01,
    )
    root.actuator.add("motor", name=name, joint=joint, gear=[gear], ctrllimited=True, ctrlrange=[-1, 1])


def morphogen_path(path: Path, with_xml: bool = False):
    robot = build(load_robot(path))
    if with_xml:
        robot.xml  # noqa: B018  (computing the cached property is the point)
    return robot.model


def median_ms(fn, repeats: int) -> float:
    fn()  # warm caches (pydantic schemas, imports) before timing
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


# Fields that hold or depend on names (dm_control's differ: '_' for '/'), not the physics.
_NAME_FIELDS = ("names", "names_map", "paths", "nnames", "nnames_map", "npaths", "signature", "nbuffer")
# Checked first, so that a mismatch there is reported by name (the loop checks them again).
KEY_FIELDS = ("nq", "nv", "nu", "nbody", "njnt", "ngeom", "nkey", "qpos0", "key_qpos")
OPTIONS = ("timestep", "jacobian", "integrator", "cone", "solver", "iterations", "tolerance", "gravity")


def _numeric_fields(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    """Every size and array of the compiled model, names aside."""
    out = {}
    for key in dir(model):
        if key.startswith("_") or key in _NAME_FIELDS or key.startswith("name_"):
            continue
        value = getattr(model, key)
        if isinstance(value, np.ndarray) or (isinstance(value, (int, float)) and not isinstance(value, bool)):
            out[key] = np.asarray(value)
    return out


def model_differences(ref: mujoco.MjModel, other: mujoco.MjModel) -> list[str]:
    """The fields where `other` is not `ref` (options and every numeric field, names aside)."""
    diffs = []
    for opt in OPTIONS:
        a, b = getattr(ref.opt, opt), getattr(other.opt, opt)
        if not np.array_equal(a, b):
            diffs.append(f"opt.{opt}: {a} != {b}")
    ref_fields, other_fields = _numeric_fields(ref), _numeric_fields(other)
    for key in KEY_FIELDS + tuple(k for k in sorted(ref_fields) if k not in KEY_FIELDS):
        a, b = ref_fields[key], other_fields.get(key)
        if b is None or a.shape != b.shape:
            diffs.append(f"{key}: shape {a.shape} != {None if b is None else b.shape}")
        elif not np.allclose(a, b, rtol=1e-12, atol=1e-12, equal_nan=True):
            diffs.append(f"{key}: max |difference| {np.max(np.abs(a.astype(float) - b.astype(float))):.3g}")
    return diffs


def check_same_model(name: str, models: dict[str, mujoco.MjModel]) -> None:
    """AssertionError unless every path compiled the model morphogen builds."""
    ref = models["morphogen"]
    for label, model in models.items():
        diffs = model_differences(ref, model)
        if diffs:
            raise AssertionError(f"{name}: {label} differs from morphogen's model: " + "; ".join(diffs[:8]))


def row(name: str, segments: int, repeats: int) -> str:
    """One table row: the three paths timed for one centipede, after checking they build the
    same model."""
    path = ROBOTS / f"{name}.yaml"
    physics = Physics.of(path, segments)
    paths = {
        "morphogen": lambda: morphogen_path(path),
        "+xml": lambda: morphogen_path(path, with_xml=True),
        "bare": lambda: bare_mjspec(segments, physics),
        "mjcf": lambda: dm_control_mjcf(segments, physics),
    }
    models = {label: fn() for label, fn in paths.items()}
    check_same_model(name, models)
    ms = {label: median_ms(fn, repeats) for label, fn in paths.items()}
    ratio, bare = ms["morphogen"] / ms["bare"], ms["bare"]
    m = models["morphogen"]
    return (
        f"{name:<14}{ms['morphogen']:>9.2f}ms{ms['+xml']:>7.2f}ms{bare:>7.2f}ms{ms['mjcf']:>7.2f}ms"
        f"{ratio:>11.2f}x{ms['mjcf'] / bare:>10.2f}x  nv={m.nv} dt={m.opt.timestep:g} "
        f"jacobian={mujoco.mjtJacobian(m.opt.jacobian).name.removeprefix('mjJAC_').lower()} nkey={m.nkey}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=50)
    args = parser.parse_args()
    print(
        f"{'robot':<14}{'morphogen':>11}{'+xml':>9}{'MjSpec':>9}{'mjcf':>9}{'morph/bare':>12}{'mjcf/bare':>11}"
        "  the one model all paths build (checked field by field)"
    )
    for name, segments in (("centipede-6", 3), ("centipede-12", 6), ("centipede-24", 12)):
        print(row(name, segments, args.repeats))


if __name__ == "__main__":
    main()
