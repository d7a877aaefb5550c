"""Errors that name the file, the field path and the fix."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Problem:
    """One thing wrong with one field of one file."""

    file: str
    field: str
    message: str

    def __str__(self) -> str:
        where = f"{self.file}: {self.field}" if self.field else self.file
        return f"{where}: {self.message}"


class SpecError(ValueError):
    """A robot spec (or its `extends` chain) is invalid; carries every problem found."""

    def __init__(self, problems: list[Problem]):
        self.problems = problems
        super().__init__("\n".join(str(p) for p in problems))

    @classmethod
    def single(cls, file: str | Path, field: str, message: str) -> SpecError:
        return cls([Problem(str(file), field, message)])


class BuildError(RuntimeError):
    """MuJoCo refused a design that passed validation, or output would clobber another robot."""
