"""The experiment matrix: stages of experiment specs in priority order, run in one Ray session
(`memo experiment matrix experiments/matrix/all.yaml`).

A matrix file names stages; each stage is what one `memo experiment run SPEC... --order O
--methods M...` would run. Run as one invocation, a free core always takes the first ready job
of the earliest stage that has one, so a stage's last long jobs run beside the next stage's
first, where one invocation per stage would leave a core idle until the stage's last job ends.
Spec paths are relative to the matrix file; a spec several stages name is loaded once and its
jobs run once (the earliest stage that selects a job gives its place).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from memo.errors import RunError
from memo.experiments.runner import Stage
from memo.experiments.spec import ExperimentSpec, Method, load_experiment
from morphogen.errors import SpecError
from morphogen.spec.safe_yaml import read_yaml


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class StageFile(_Strict):
    title: str = Field(min_length=1)
    specs: tuple[str, ...] = Field(min_length=1)  # experiment YAMLs, relative to the matrix file
    order: Literal["spec", "method"] = "spec"  # runner.ORDERS
    methods: tuple[Method, ...] | None = None  # None: every method of the specs


class MatrixFile(_Strict):
    stages: tuple[StageFile, ...] = Field(min_length=1)
    # The specs of the overview written at the end (default: every spec of the stages, in order).
    overview: tuple[str, ...] | None = None


@dataclass(frozen=True)
class Matrix:
    stages: list[Stage]
    overview: list[tuple[Path, ExperimentSpec]]  # the overview's spec files and specs


def load_matrix(path: str | Path) -> Matrix:
    """Read a matrix YAML and every spec it names; one RunError naming the file, the field and
    every bad entry."""
    path = Path(path)
    if not path.is_file():
        raise RunError(f"{path}: matrix file not found")
    try:
        data = read_yaml(path, "experiment matrix")
        parsed = MatrixFile.model_validate(data)
    except SpecError as err:
        raise RunError(str(err)) from None
    except ValidationError as err:
        lines = [f"{path}: {'.'.join(map(str, e['loc']))}: {e['msg']}" for e in err.errors()]
        raise RunError("\n".join(lines)) from None
    loaded: dict[str, ExperimentSpec] = {}
    errors: list[str] = []

    def spec_at(name: str, field: str) -> ExperimentSpec | None:
        if name not in loaded:
            where = path.parent / name
            if not where.is_file():
                errors.append(
                    f"{path}: {field}: {name!r} not found (spec paths are relative to the matrix file)"
                )
                return None
            try:
                loaded[name] = load_experiment(where)
            except RunError as err:
                errors.append(f"{path}: {field}: {err}")
                return None
        return loaded[name]

    stages = []
    for i, stage in enumerate(parsed.stages):
        specs = [spec_at(name, f"stages.{i}.specs.{j}") for j, name in enumerate(stage.specs)]
        found = tuple(s for s in specs if s is not None)
        known = {m for s in found for m in s.methods}
        unknown = [m for m in stage.methods or () if m not in known]
        if unknown and len(found) == len(specs):
            errors.append(
                f"{path}: stages.{i}.methods: {', '.join(unknown)}: not a method of this stage's specs "
                f"(theirs: {', '.join(sorted(known))}); remove it or add a spec that has it"
            )
        stages.append(Stage(found, stage.order, stage.methods, stage.title))
    names = (
        parsed.overview
        if parsed.overview is not None
        else list(dict.fromkeys(n for s in parsed.stages for n in s.specs))
    )
    overview = [(path.parent / n, spec_at(n, f"overview.{k}")) for k, n in enumerate(names)]
    if errors:
        raise RunError("\n".join(dict.fromkeys(errors)))
    return Matrix(stages, overview)
