"""Body plans: assemble module builders into centipedes, worms, hybrids and claws."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import mujoco

from morphogen.build import modules as mods
from morphogen.build.context import BuildContext, TypeMismatch
from morphogen.errors import BuildError, SpecError
from morphogen.partition import Partition
from morphogen.spec.modules import HeadSpec, LegSpec, SegmentSpec
from morphogen.spec.robots import CentipedeSpec, ClawSpec, HybridSpec, RobotSpec, WormSpec

CLEARANCE = 0.01  # m above the floor at which walkers start, so they settle rather than pop


@dataclass(frozen=True)
class BuiltRobot:
    """A robot spec built into MuJoCo: the MjSpec, its robot-only XML and the partition."""

    spec: RobotSpec
    mjspec: mujoco.MjSpec
    xml: str
    partition: Partition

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
        raise BuildError(f"{source}: MuJoCo refused the design: {err}") from None
    partition.check_against(model)
    built = BuiltRobot(spec=spec, mjspec=mjspec, xml=mjspec.to_xml(), partition=partition)
    built.__dict__["model"] = model  # already compiled: seed the cached_property
    return built


def _walker_height(seg: SegmentSpec, leg: LegSpec | None) -> float:
    drop = mods.leg_drop(leg) if leg is not None else 0.0
    return max(seg.radius, drop) + CLEARANCE


def _add_chain(ctx: BuildContext, plan: list[tuple[SegmentSpec, LegSpec | None]],
               head: HeadSpec | None) -> str:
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
            pos = (-(seg.length / 2 + seg.radius + seg.gap + plan[i + 1][0].length / 2 + plan[i + 1][0].radius), 0.0, 0.0)
        parent = body
    return "seg0"


def _centipede(ctx: BuildContext, spec: CentipedeSpec) -> str:
    return _add_chain(ctx, [(spec.segment, spec.leg)] * spec.segments, spec.head)


def _worm(ctx: BuildContext, spec: WormSpec) -> str:
    return _add_chain(ctx, [(spec.segment, None)] * spec.segments, spec.head)


def _hybrid(ctx: BuildContext, spec: HybridSpec) -> str:
    plan = [(spec.worm_segment, None)] * spec.worm_segments + [(spec.segment, spec.leg)] * spec.legged_segments
    return _add_chain(ctx, plan, spec.head)


def _claw(ctx: BuildContext, spec: ClawSpec) -> str:
    palm = mods.add_arm_and_palm(ctx, ctx.mjspec.worldbody, spec.arm, spec.palm)
    for i in range(spec.fingers):
        angle = 2 * math.pi * i / spec.fingers
        mods.add_finger(ctx, palm, f"finger{i}", spec.finger, spec.palm, angle)
    return "palm"


_BODY_PLANS = {"centipede": _centipede, "worm": _worm, "hybrid": _hybrid, "claw": _claw}
