"""Shared fixtures of the env tests: built robots cached once per session."""

from __future__ import annotations

import functools
from pathlib import Path

import morphogen

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = sorted((ROOT / "robots").glob("*.yaml"))
LOCOMOTION_TASKS = (
    "locomotion-frozen",
    "locomotion-flat",
    "locomotion-ridged",
    "locomotion-gap",
    "locomotion-stepped",
)
GRASP_TASKS = ("grasp-cube", "grasp-sphere")


@functools.cache
def built(name: str) -> morphogen.BuiltRobot:
    return morphogen.build_file(ROOT / "robots" / f"{name}.yaml")


def is_claw(path: Path) -> bool:
    return path.stem.startswith("claw")


def robot_task_pairs() -> list[tuple[str, str]]:
    return [(p.stem, t) for p in ROBOTS for t in (GRASP_TASKS if is_claw(p) else LOCOMOTION_TASKS)]
