"""What the CLI prints, as data: a robot's summary and the difference between two designs."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Any

from morphogen.build import BuiltRobot


@dataclass(frozen=True)
class Summary:
    name: str
    kind: str
    modules: dict[str, int]  # type -> how many modules of it
    joints: int  # actuated joints (the root's free joint is not counted)
    actuators: int
    mass: float  # kg, whole robot


def summarize(robot: BuiltRobot) -> Summary:
    part = robot.partition
    return Summary(
        name=robot.name,
        kind=robot.spec.kind if robot.spec is not None else "imported",  # an import has no spec
        modules=dict(Counter(m.type for m in part.modules)),
        joints=len(part.joints),
        actuators=len(part.actuators),
        mass=float(robot.model.body_mass.sum()),
    )


@dataclass(frozen=True)
class DesignDiff:
    """How two designs relate, module type by module type.

    transferable: types in both with the same joint slots: their controllers transfer.
    incompatible: types in both whose slots differ: same name, but weights do not fit.
    counts: type -> (modules in a, modules in b); fields: dotted spec field -> (a value, b value).
    """

    a: str
    b: str
    transferable: tuple[str, ...]
    incompatible: dict[str, tuple[tuple[str, ...], tuple[str, ...]]]
    only_a: tuple[str, ...]
    only_b: tuple[str, ...]
    counts: dict[str, tuple[int, int]]
    fields: dict[str, tuple[Any, Any]]


def diff(a: BuiltRobot, b: BuiltRobot) -> DesignDiff:
    types_a, types_b = a.partition.types, b.partition.types
    shared = sorted(set(types_a) & set(types_b))
    count_a, count_b = summarize(a).modules, summarize(b).modules
    return DesignDiff(
        a=a.name,
        b=b.name,
        transferable=tuple(t for t in shared if types_a[t] == types_b[t]),
        incompatible={t: (types_a[t], types_b[t]) for t in shared if types_a[t] != types_b[t]},
        only_a=tuple(sorted(set(types_a) - set(types_b))),
        only_b=tuple(sorted(set(types_b) - set(types_a))),
        counts={t: (count_a.get(t, 0), count_b.get(t, 0)) for t in sorted(set(types_a) | set(types_b))},
        fields=field_differences(a.spec.model_dump(mode="json"), b.spec.model_dump(mode="json")),
    )


def field_differences(a: Any, b: Any, prefix: str = "") -> dict[str, tuple[Any, Any]]:
    """Dotted paths where two spec dumps differ; mappings recurse, anything else compares whole."""
    if isinstance(a, dict) and isinstance(b, dict):
        found: dict[str, tuple[Any, Any]] = {}
        for key in sorted(set(a) | set(b), key=lambda k: (k not in a, list(a).index(k) if k in a else 0)):
            path = f"{prefix}.{key}" if prefix else key
            found.update(field_differences(a.get(key), b.get(key), path))
        return found
    return {} if a == b else {prefix: (a, b)}
