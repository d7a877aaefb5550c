"""Shared by the robot tests: the shipped robot files, each built once per test session."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import pytest

from morphogen import build_file

ROOT = Path(__file__).resolve().parents[2]
ROBOT_FILES = sorted((ROOT / "robots").glob("*.yaml"))

every_robot = pytest.mark.parametrize("path", ROBOT_FILES, ids=[p.stem for p in ROBOT_FILES])
"""Parametrise a test over every robots/*.yaml as `path`."""


@cache
def built(path: Path):
    return build_file(path)


def assert_invariants(robot) -> None:
    """What every built robot must satisfy, shipped or generated."""
    model, part = robot.model, robot.partition
    actuated = [model.joint(int(model.actuator_trnid[a, 0])).name for a in range(model.nu)]
    assert sorted(part.joints) == sorted(actuated), "each actuated joint in exactly one module"
    assert len(part.joints) == len(set(part.joints))
    for module in part.modules:
        slots = tuple(j.rsplit("/", 1)[-1] for j in module.joints)
        assert slots == part.types[module.type], f"{module.name} does not follow its type's slots"
        assert module.actuators == module.joints
        assert all(model.body(b).id > 0 for b in module.bodies)
    kinds = {}
    for module in part.modules:
        signature = tuple(int(model.joint(j).type[0]) for j in module.joints)
        assert kinds.setdefault(module.type, signature) == signature, (
            f"type {module.type} differs in joint kinds"
        )
    assert model.body(part.root_body).id > 0
    part.check_against(model)
    assert part.indices(model).actuator.shape == (model.nu,)
