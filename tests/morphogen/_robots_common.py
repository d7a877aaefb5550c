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
