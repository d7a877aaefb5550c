"""Load robot YAML files: resolve `extends` chains, validate, report every problem at once.

Every key remembers the file it was written in (its origin), so an error in a value inherited
through `extends` names the ancestor file where the bad key actually is.
"""

from __future__ import annotations

import difflib
import types
import typing
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from morphogen.errors import Problem, SpecError
from morphogen.spec.robots import ROBOT_ADAPTER, ROBOT_CLASSES, RobotSpec, TreeSpec, structural_problems
from morphogen.spec.safe_yaml import read_yaml
from morphogen.spec.tree import MODULE_USES, ROOT_USES

Loc = tuple[str, ...]
Origins = dict[Loc, str]
"""Key path (('leg', 'links')) -> the file that wrote it; later files in a chain win."""


def deep_merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    """`override` wins; nested mappings merge key by key, everything else is replaced."""
    merged = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = deep_merge(merged[key], value)
        else:
            merged[key] = value
    return merged


def _read_mapping(shown: str) -> dict[str, Any]:
    data = read_yaml(shown, "robot file")
    if not isinstance(data, dict):
        raise SpecError.single(shown, "", "must be a YAML mapping (key: value lines)")
    return data


def _origins(data: dict[str, Any], file: str, prefix: Loc = ()) -> Origins:
    found: Origins = {}
    for key, value in data.items():
        loc = (*prefix, str(key))
        found[loc] = file
        if isinstance(value, dict):
            found.update(_origins(value, file, loc))
    return found


def resolve_with_origins(
    path: Path, _chain: tuple[Path, ...] = (), *, allow_outside: bool = False
) -> tuple[dict[str, Any], Origins]:
    """The raw mapping of `path` with its `extends` ancestors merged underneath, and origins.

    An `extends` must name a file inside the folder of the file that writes it (or below it,
    after resolving symlinks and `..`), unless `allow_outside`: a robot file cannot make the
    tools read, and quote, an arbitrary file elsewhere on the machine.
    """
    shown = str(path)
    path = path.resolve()
    data = _read_mapping(shown)
    parent = data.pop("extends", None)
    own = _origins(data, shown)
    if parent is None:
        return data, own
    if not isinstance(parent, str) or not parent:
        raise SpecError.single(shown, "extends", "must be a file name, e.g. extends: centipede-6.yaml")
    parent_path = path.parent / parent
    if not allow_outside and not parent_path.resolve().is_relative_to(path.parent):
        raise SpecError.single(
            shown,
            "extends",
            f"'{parent}' is outside {path.parent}, the folder of this file; extends may only name "
            "files in that folder or below it: copy the base design next to this file (memo's "
            "commands always refuse it; morphogen's take --allow-outside, and build_file "
            "allow_outside=True, for a file you trust)",
        )
    if not parent_path.is_file():
        raise SpecError.single(
            shown,
            "extends",
            f"'{parent}' not found (looked for {parent_path}); paths are relative to this file",
        )
    if parent_path.resolve() in (*_chain, path):
        cycle = " -> ".join(p.name for p in (*_chain, path, parent_path.resolve()))
        raise SpecError.single(shown, "extends", f"cyclic extends: {cycle}")
    shown_parent = str(Path(shown).parent / parent)
    base, base_origins = resolve_with_origins(
        Path(shown_parent), (*_chain, path), allow_outside=allow_outside
    )
    return deep_merge(base, data), {**base_origins, **own}


def resolve_extends(path: Path, *, allow_outside: bool = False) -> dict[str, Any]:
    """The raw mapping of `path` with its `extends` ancestors merged underneath it."""
    return resolve_with_origins(Path(path), allow_outside=allow_outside)[0]


def _origin(loc: Loc, origins: Origins, source: str) -> str:
    """The file that wrote the longest prefix of `loc`; `source` for keys nobody wrote."""
    for end in range(len(loc), 0, -1):
        if loc[:end] in origins:
            return origins[loc[:end]]
    return source


def validate_mapping(data: dict[str, Any], source: str, origins: Origins | None = None) -> RobotSpec:
    """Validate a resolved mapping; every problem becomes one Problem naming its file."""
    origins = origins or {}
    try:
        spec = ROBOT_ADAPTER.validate_python(data)
    except ValidationError as err:
        problems = [_problem(e, data, origins, source) for e in err.errors()]
        raise SpecError(problems) from None
    problems = [
        Problem(_origin(tuple(field.split(".")), origins, source), field, message)
        for field, message in structural_problems(spec, written={loc[0] for loc in origins})
    ]
    if problems:
        raise SpecError(problems)
    return spec


def _problem(error: Any, data: dict[str, Any], origins: Origins, source: str) -> Problem:
    raw = tuple(str(p) for p in error["loc"])
    if raw and raw[0] in ROBOT_CLASSES:
        raw = raw[1:]  # pydantic prefixes the discriminator tag ('centipede'); users never wrote it
    model = ROBOT_CLASSES.get(data.get("kind")) if isinstance(data.get("kind"), str) else None
    loc = _without_module_tags(raw) if model is TreeSpec else raw
    if error["type"] in ("union_tag_invalid", "union_tag_not_found") and loc and _is_module(loc):
        loc = (*loc, "use")  # a tree module's `use:` names no library module
    field = ".".join(loc) or "kind"
    return Problem(_origin(loc, origins, source), field, _message(error, model, raw, loc))


def _is_module(loc: Loc) -> bool:
    """`root` or `modules.<n>`: where a tree's module (discriminated on `use`) sits."""
    return loc == ("root",) or (len(loc) == 2 and loc[0] == "modules" and loc[1].isdigit())


def _without_module_tags(loc: Loc) -> Loc:
    """A tree's error path without pydantic's `use` tags (modules.2.leg.links -> modules.2.links)."""
    kept: list[str] = []
    for part in loc:
        if _is_module(tuple(kept)) and part in (*MODULE_USES, *ROOT_USES):
            continue
        kept.append(part)
    return tuple(kept)


def _message(error: Any, robot_model: type[BaseModel] | None, raw: Loc, loc: Loc) -> str:
    """`raw`: the error's path with tree modules' `use` tags (to find the spec class); `loc`: as shown."""
    kind = error["type"]
    if kind == "extra_forbidden":
        return _unknown_key_message(robot_model, raw)
    if kind.startswith("union_tag") and error.get("ctx", {}).get("discriminator") == "'use'":
        uses = ROOT_USES if loc[0] == "root" else MODULE_USES
        if kind == "union_tag_not_found":
            return f"missing 'use': the library module this is (one of: {', '.join(uses)})"
        tag = error["ctx"]["tag"]
        close = difflib.get_close_matches(str(tag), uses, n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        if tag == "arm" and loc[0] != "root":
            hint = "; an arm is a claw's base: write it as the root"
        if loc[0] == "root" and tag in MODULE_USES:
            hint = "; the root is a walker's segment or a claw's arm, and the rest attach to it"
        return f"use must be one of: {', '.join(uses)} (got {tag!r}){hint}"
    if kind == "union_tag_invalid":
        return f"kind must be one of: {', '.join(ROBOT_CLASSES)} (got {error['input'].get('kind')!r})"
    if kind == "union_tag_not_found":
        return f"missing 'kind' (one of: {', '.join(ROBOT_CLASSES)})"
    if kind == "model_attributes_type":
        return "must be a mapping (key: value lines)"
    message = error["msg"].removeprefix("Value error, ")
    if kind != "missing" and isinstance(error.get("input"), (str, int, float, bool, type(None))):
        message += f" (got {error['input']!r})"
    described = _field_info(robot_model, raw)
    if described is not None and described.description and kind != "missing":
        message += f" — {described.description}"
    return message


def _unknown_key_message(robot_model: type[BaseModel] | None, loc: Loc) -> str:
    parent = _model_at(robot_model, loc[:-1])
    if parent is None:
        return "unknown key (check the spelling)"
    return unknown_key_message(loc[-1], parent.model_fields)


def unknown_key_message(key: str, allowed) -> str:
    """'unknown key; did you mean ...? allowed here: ...': for any YAML mapping read into a model
    (robots here, memo's experiment specs)."""
    allowed = sorted(allowed)
    close = difflib.get_close_matches(key, allowed, n=1)
    hint = f"did you mean '{close[0]}'? " if close else ""
    return f"unknown key; {hint}allowed here: {', '.join(allowed)}"


def _model_at(model: type[BaseModel] | None, loc: Loc) -> type[BaseModel] | None:
    """The spec class a key path leads to (list indices are skipped, and a tag after a union of
    classes picks one: modules.2.leg -> LegModule), or None."""
    choices: list[type[BaseModel]] = [model] if model is not None else []
    for part in loc:
        if not choices:
            return None
        if part.isdigit():
            continue
        tagged = [c for c in choices if _tag(c) == part]
        if len(choices) > 1 and tagged:
            choices = tagged
            continue
        info = choices[0].model_fields.get(part)
        choices = _models_in(info.annotation) if info is not None else []
    return choices[0] if choices else None


def _tag(model: type[BaseModel]) -> str | None:
    """The `use` literal of a tree module class (its discriminator), or None."""
    info = model.model_fields.get("use")
    args = typing.get_args(info.annotation) if info is not None else ()
    return args[0] if len(args) == 1 and isinstance(args[0], str) else None


def _field_info(model: type[BaseModel] | None, loc: Loc):
    """The pydantic FieldInfo of the last named key in `loc` (for its description), or None."""
    named = [i for i, part in enumerate(loc) if not part.isdigit()]
    if not named:
        return None
    parent = _model_at(model, loc[: named[-1]])
    return parent.model_fields.get(loc[named[-1]]) if parent is not None else None


def _models_in(annotation: Any) -> list[type[BaseModel]]:
    """The BaseModels inside an annotation such as `LegSpec`, `HeadSpec | None`, `tuple[X, ...]`,
    a union of module classes (several: a tag in the path picks one)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    found: list[type[BaseModel]] = []
    if typing.get_origin(annotation) in (typing.Union, types.UnionType, tuple, list, typing.Annotated):
        for arg in typing.get_args(annotation):
            found += [m for m in _models_in(arg) if m not in found]
    return found


def load_robot(path: str | Path, *, allow_outside: bool = False) -> RobotSpec:
    """Read a robot YAML file (following `extends`) into a validated RobotSpec.

    Raises SpecError. The file is read within morphogen.spec.safe_yaml's limits; `extends`
    stays inside the folder of the file that writes it unless `allow_outside`.
    """
    data, origins = resolve_with_origins(Path(path), allow_outside=allow_outside)
    return validate_mapping(data, str(path), origins)
