"""Robot specs: a body plan made of module specs, discriminated on `kind`."""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import Field, TypeAdapter

from morphogen.spec.base import Spec
from morphogen.spec.modules import ArmSpec, FingerSpec, HeadSpec, LegSpec, PalmSpec, SegmentSpec

RobotName = Annotated[str, Field(pattern=r"^[a-z0-9][a-z0-9_.-]*$", max_length=64)]


class PhysicsSpec(Spec):
    """Simulation settings written into the model's <option>."""

    timestep: float = Field(0.005, gt=0.0, le=0.05, description="s per physics step")
    friction: float = Field(1.0, gt=0.0, le=5.0, description="sliding friction of robot geoms")


class _Robot(Spec):
    name: RobotName
    description: str = ""
    physics: PhysicsSpec = PhysicsSpec()


class CentipedeSpec(_Robot):
    """A chain of body segments, each carrying a left and a right leg."""

    kind: Literal["centipede"]
    segments: int = Field(3, ge=1, le=32, description="body segments; legs = 2 x segments")
    segment: SegmentSpec = SegmentSpec()
    leg: LegSpec = LegSpec()
    head: HeadSpec | None = HeadSpec()


class WormSpec(_Robot):
    """A chain of body segments with no legs."""

    kind: Literal["worm"]
    segments: int = Field(6, ge=2, le=32)
    segment: SegmentSpec = SegmentSpec()
    head: HeadSpec | None = HeadSpec()


class HybridSpec(_Robot):
    """Worm segments in front, then legged segments."""

    kind: Literal["hybrid"]
    worm_segments: int = Field(3, ge=1, le=32)
    legged_segments: int = Field(3, ge=1, le=32)
    worm_segment: SegmentSpec = SegmentSpec()
    segment: SegmentSpec = SegmentSpec()
    leg: LegSpec = LegSpec()
    head: HeadSpec | None = HeadSpec()


class ClawSpec(_Robot):
    """An arm carrying a palm with N fingers evenly spaced around it."""

    kind: Literal["claw"]
    fingers: int = Field(4, ge=1, le=12, description="number of fingers (at least 1)")
    arm: ArmSpec = ArmSpec()
    palm: PalmSpec = PalmSpec()
    finger: FingerSpec = FingerSpec()


RobotSpec = Annotated[
    Union[CentipedeSpec, WormSpec, HybridSpec, ClawSpec], Field(discriminator="kind")
]
ROBOT_ADAPTER: TypeAdapter[RobotSpec] = TypeAdapter(RobotSpec)
