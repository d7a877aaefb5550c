"""Load robot YAML files: resolve `extends` chains, validate, report every problem at once."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from morphogen.errors import Problem, SpecError
from morphogen.spec.robots import ROBOT_ADAPTER, RobotSpec


def deep_merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    """`override` wins; nested mappings merge key by key, everything else is replaced."""
    merged = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = deep_merge(merged[key], value)
        else:
            merged[key] = value
    return merged


def _read_mapping(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise SpecError.single(path, "", "file not found") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise SpecError.single(path, "", f"not valid YAML: {err}") from None
    if not isinstance(data, dict):
        raise SpecError.single(path, "", "must be a YAML mapping (key: value lines)")
    return data


def resolve_extends(path: Path, _chain: tuple[Path, ...] = ()) -> dict[str, Any]:
    """The raw mapping of `path` with its `extends` ancestors merged underneath it."""
    path = path.resolve()
    if path in _chain:
        cycle = " -> ".join(p.name for p in (*_chain, path))
        raise SpecError.single(path, "extends", f"cyclic extends: {cycle}")
    data = _read_mapping(path)
    parent = data.pop("extends", None)
    if parent is None:
        return data
    if not isinstance(parent, str):
        raise SpecError.single(path, "extends", "must be a file name, e.g. extends: centipede-6.yaml")
    parent_path = (path.parent / parent).resolve()
    if not parent_path.exists():
        raise SpecError.single(
            path, "extends", f"'{parent}' not found (looked for {parent_path}); paths are relative to this file"
        )
    return deep_merge(resolve_extends(parent_path, (*_chain, path)), data)


def _field_path(loc: tuple[Any, ...]) -> str:
    # pydantic puts the discriminator tag ('centipede') in the location; users never wrote it.
    parts = [str(p) for p in loc[1:]] if loc and isinstance(loc[0], str) and len(loc) > 1 else [str(p) for p in loc]
    return ".".join(parts)


def validate_mapping(data: dict[str, Any], source: str) -> RobotSpec:
    """Validate a resolved mapping; every pydantic error becomes one Problem naming `source`."""
    try:
        return ROBOT_ADAPTER.validate_python(data)
    except ValidationError as err:
        problems = [
            Problem(source, _field_path(e["loc"]) or "kind", _message(e)) for e in err.errors()
        ]
        raise SpecError(problems) from None


def _message(error: Any) -> str:
    if error["type"] == "extra_forbidden":
        return "unknown key (check the spelling; see `morphogen validate --help` for the schema)"
    if error["type"] == "union_tag_invalid":
        return "kind must be one of: centipede, worm, hybrid, claw"
    if error["type"] == "union_tag_not_found":
        return "missing 'kind' (one of: centipede, worm, hybrid, claw)"
    return error["msg"]


def load_robot(path: str | Path) -> RobotSpec:
    """Read a robot YAML file (following `extends`) into a validated RobotSpec."""
    path = Path(path)
    return validate_mapping(resolve_extends(path), str(path))
