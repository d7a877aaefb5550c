"""Body plans: assemble module builders into centipedes, worms, hybrids and claws."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from functools import cached_property

import mujoco

from morphogen.build import modules as mods
from morphogen.build.context import BuildContext, TypeMismatch
from morphogen.errors import BuildError, Problem, SpecError
from morphogen.partition import Partition
from morphogen.spec.modules import HeadSpec, LegSpec, SegmentSpec
from morphogen.spec.robots import SPARSE_FROM_DOFS, CentipedeSpec, ClawSpec, HybridSpec, RobotSpec, WormSpec

CLEARANCE = 0.01  # m above the floor at which walkers start, so they settle rather than pop


@dataclass(frozen=True)
class BuiltRobot:
    """A robot spec built into MuJoCo: the MjSpec, its robot-only XML and the partition.

    `xml` and `model` are computed on first use and cached (`build` seeds `model`, since it
    compiles anyway to check the design). Treat `mjspec` as read-only: copy it to extend it
    (as `scene.scene_spec` does), or the cached XML and model would disagree with it.
    """

    spec: RobotSpec
    mjspec: mujoco.MjSpec
    partition: Partition

    @cached_property
    def xml(self) -> str:
        """robot.xml text. Lazy: MjSpec.to_xml costs about as much as building the model."""
        return self.mjspec.to_xml()

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def is_claw(self) -> bool:
        return self.spec.kind == "claw"

    @cached_property
    def model(self) -> mujoco.MjModel:
        """The robot alone, compiled (no floor). For simulation use `scene.build_scene`."""
        return self.mjspec.compile()


def build(spec: RobotSpec, source: str = "<spec>") -> BuiltRobot:
    """RobotSpec -> MjSpec -> compiled model + partition. Raises SpecError / BuildError."""
    mjspec = mujoco.MjSpec()
    mjspec.modelname = spec.name
    mjspec.compiler.degree = False
    mjspec.compiler.autolimits = True
    mjspec.option.timestep = spec.physics.timestep
    mjspec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    ctx = BuildContext(mjspec=mjspec, friction=spec.physics.friction)
    try:
        root = _BODY_PLANS[spec.kind](ctx, spec)
    except TypeMismatch as err:
        # Backstop: the loader's structural check should have caught this already.
        raise SpecError.single(source, f"{err.type_name} (type)", str(err)) from None
    mjspec.add_key(name="home", qpos=ctx.qpos_home)
    partition = Partition(
        robot=spec.name,
        root_body=root,
        types={t: tuple(s for s, _ in slots) for t, slots in ctx.type_slots.items()},
        modules=tuple(ctx.modules),
    )
    try:
        model = mjspec.compile()
    except ValueError as err:
        raise _refused(spec, source, str(err)) from None
    partition.check_against(model)
    _set_jacobian(mjspec, model, spec.physics.jacobian)
    built = BuiltRobot(spec=spec, mjspec=mjspec, partition=partition)
    built.__dict__["model"] = model  # already compiled: seed the cached_property
    return built


def _set_jacobian(mjspec: mujoco.MjSpec, model: mujoco.MjModel, choice: str) -> None:
    """The Jacobian layout into the spec (every scene copies it) and the compiled model."""
    if choice == "auto":
        choice = "sparse" if model.nv >= SPARSE_FROM_DOFS else "dense"
    layout = mujoco.mjtJacobian.mjJAC_SPARSE if choice == "sparse" else mujoco.mjtJacobian.mjJAC_DENSE
    mjspec.option.jacobian = layout
    model.opt.jacobian = layout


def _refused(spec: RobotSpec, source: str, error: str) -> BuildError:
    """MuJoCo's compile error as one Problem naming the spec field behind the element."""
    lines = [line.strip() for line in error.splitlines() if line.strip()]
    reason = lines[0].removeprefix("Error: ") if lines else error
    match = re.search(r"Element name '([^']*)'", error)
    element = match.group(1) if match else ""
    where = f" (at MuJoCo element '{element}')" if element else ""
    return BuildError(
        [Problem(source, field_of_element(spec, element), f"MuJoCo refused the design: {reason}{where}")]
    )


def field_of_element(spec: RobotSpec, element: str) -> str:
    """The spec field that produced a generated MuJoCo name ('seg1/left_leg/shin' -> leg.links.1)."""
    parts = element.split("/")
    if not element:
        return ""
    if parts[0].startswith("finger") and spec.kind == "claw":
        return _link_field("finger", spec.finger, parts[1:])
    if parts[0] in ("arm", "palm"):
        return parts[0]
    if len(parts) > 1 and parts[1] in ("left_leg", "right_leg"):
        return _link_field("leg", spec.leg, parts[2:])
    if len(parts) > 1 and parts[1] == "head":
        return "head"
    if spec.kind == "hybrid" and parts[0].removeprefix("seg").isdigit():
        return "worm_segment" if int(parts[0].removeprefix("seg")) < spec.worm_segments else "segment"
    return "segment"


def _link_field(field: str, chain, rest: list[str]) -> str:
    names = [link.name for link in chain.links]
    return f"{field}.links.{names.index(rest[0])}" if rest and rest[0] in names else field


def _walker_height(seg: SegmentSpec, leg: LegSpec | None) -> float:
    drop = mods.leg_drop(leg) if leg is not None else 0.0
    return max(seg.radius, drop) + CLEARANCE


def _add_chain(
    ctx: BuildContext, plan: list[tuple[SegmentSpec, LegSpec | None]], head: HeadSpec | None
) -> str:
    """A chain of segments from the front (seg0, the root) backwards along -x."""
    z = max(_walker_height(seg, leg) for seg, leg in plan)
    ctx.qpos_home.extend([0.0, 0.0, z, 1.0, 0.0, 0.0, 0.0])
    parent, pos = ctx.mjspec.worldbody, (0.0, 0.0, z)
    for i, (seg, leg) in enumerate(plan):
        name = f"seg{i}"
        body = mods.add_segment(ctx, parent, name, seg, pos, root=(i == 0))
        if i == 0 and head is not None:
            mods.add_head(ctx, body, name, seg, head)
        if leg is not None:
            for side, label in ((1, "left"), (-1, "right")):
                mods.add_leg(ctx, body, f"{name}/{label}_leg", leg, (0.0, side * seg.radius, 0.0), side)
        if i + 1 < len(plan):
            pos = (
                -(seg.length / 2 + seg.radius + seg.gap + plan[i + 1][0].length / 2 + plan[i + 1][0].radius),
                0.0,
                0.0,
            )
        parent = body
    return "seg0"


def _centipede(ctx: BuildContext, spec: CentipedeSpec) -> str:
    return _add_chain(ctx, [(spec.segment, spec.leg)] * spec.segments, spec.head)


def _worm(ctx: BuildContext, spec: WormSpec) -> str:
    return _add_chain(ctx, [(spec.segment, None)] * spec.segments, spec.head)


def _hybrid(ctx: BuildContext, spec: HybridSpec) -> str:
    plan = [(spec.worm_segment, None)] * spec.worm_segments + [
        (spec.segment, spec.leg)
    ] * spec.legged_segments
    return _add_chain(ctx, plan, spec.head)


def _claw(ctx: BuildContext, spec: ClawSpec) -> str:
    palm = mods.add_arm_and_palm(ctx, ctx.mjspec.worldbody, spec.arm, spec.palm)
    for i in range(spec.fingers):
        angle = 2 * math.pi * i / spec.fingers
        mods.add_finger(ctx, palm, f"finger{i}", spec.finger, spec.palm, angle)
    return "palm"


_BODY_PLANS = {"centipede": _centipede, "worm": _worm, "hybrid": _hybrid, "claw": _claw}
