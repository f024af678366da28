"""ROS parameter values in params files and profiles: the types a parameter can hold, and the
check of a value against a node's params file (its schema: every parameter with its default)."""

from __future__ import annotations

import math
import re
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from audio_vla_core.errors import ConfigError
from audio_vla_core.launch.yaml_lines import LineDict, load_yaml, shown

_PARAM_NAME = re.compile(r"[A-Za-z0-9_/~-]+(\.[A-Za-z0-9_/~-]+)*")


def read_params_file(path: Path) -> dict[str, Any]:
    """The flattened parameters of a single-node ROS params file (``NODE: ros__parameters:``)."""
    doc = load_yaml(path)
    if not isinstance(doc, LineDict) or len(doc) != 1:
        raise ConfigError(
            f"{path}: a params file holds one node: 'NODE_NAME: {{ros__parameters: ...}}'"
        )
    ((node, section),) = doc.items()
    if not isinstance(section, LineDict) or not isinstance(
        section.get("ros__parameters"), LineDict
    ):
        raise ConfigError(
            f"{path}:{doc.line_of(node)}: missing 'ros__parameters' (a mapping) under the node name"
        )
    return flat_parameters(section["ros__parameters"], path, {}, "")


def flat_parameters(
    params: LineDict, path: Path, schema: Mapping[str, Any], who: str
) -> dict[str, Any]:
    """``params`` with nested groups flattened to ``a.b`` names, each value a ROS parameter
    value checked against ``schema`` where it names the parameter."""
    out: dict[str, Any] = {}
    for key, value, line in _flattened(params):
        where = f"{path}:{line}{who}"
        if not _PARAM_NAME.fullmatch(key):
            raise ConfigError(
                f"{where}: parameter name {shown(key)} is not a valid ROS parameter name "
                "(names of letters, digits, _, /, ~ and -, joined by dots)"
            )
        if key in out:
            raise ConfigError(f"{where}: parameter '{key}' is given twice")
        out[key] = checked(schema, key, value, where)
    return out


def _flattened(params: LineDict, prefix: str = "") -> Iterator[tuple[str, Any, int]]:
    for key, value in params.items():
        if isinstance(value, LineDict):
            yield from _flattened(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value, params.line_of(key)


_KINDS = (
    (bool, "a bool"),
    (int, "an integer"),
    (float, "a number"),
    (str, "a string"),
    (dict, "a mapping"),
    (list, "a list"),
)


def kind_name(value: Any) -> str:
    """"a string", "a mapping", ...: what a value is, for error messages."""
    return next((name for kind, name in _KINDS if isinstance(value, kind)), type(value).__name__)


def _type_name(value: Any) -> str:
    """'a number', 'an integer', 'a list of numbers', ... for error messages."""
    if isinstance(value, list) and value:
        return f"a list of {kind_name(value[0]).split(' ', 1)[1]}s"
    return kind_name(value)


def _ros_kind(value: Any) -> type | None:
    """bool, int, float or str: the scalar types a ROS parameter holds (finite floats only)."""
    if type(value) is float and not math.isfinite(value):
        return None
    return type(value) if type(value) in (bool, int, float, str) else None


def _ros_value(value: Any, where: str) -> Any:
    """``value`` as a ROS parameter: a scalar or a list of one scalar type (a list mixing
    integers and numbers is numbers)."""
    if isinstance(value, list):
        kinds = {_ros_kind(v) for v in value}
        if kinds == {int, float}:
            return [float(v) for v in value]
        if len(kinds) <= 1 and None not in kinds:
            return value
    elif _ros_kind(value) is not None:
        return value
    if any(type(v) is float for v in (value if isinstance(value, list) else [value])):
        raise ConfigError(f"{where} must be finite, got {shown(value)}")
    raise ConfigError(
        f"{where} must be a bool, an integer, a finite number, a string or a list of one of "
        f"those, got {shown(value)}"
    )


def _compatible(expected: Any, value: Any) -> bool:
    if isinstance(expected, bool) or isinstance(value, bool):
        return isinstance(expected, bool) and isinstance(value, bool)
    if isinstance(expected, float):
        return isinstance(value, (int, float))
    if isinstance(expected, list):
        return isinstance(value, list) and (
            not expected or not value or all(_compatible(expected[0], v) for v in value)
        )
    return type(value) is type(expected)


def _as_schema_type(expected: Any, value: Any) -> Any:
    """Integers given where the schema holds numbers, as numbers."""
    if isinstance(expected, float):
        return float(value)
    if isinstance(expected, list) and expected and isinstance(expected[0], float):
        return [float(v) for v in value]
    return value


def checked(schema: Mapping[str, Any], key: str, value: Any, where: str) -> Any:
    """``value`` for parameter ``key``: of its type in ``schema`` (when there), a ROS value."""
    if key in schema and not _compatible(schema[key], value):
        raise ConfigError(
            f"{where}: parameter '{key}' must be {_type_name(schema[key])} "
            f"(like {shown(schema[key])}), got {shown(value)}"
        )
    value = _ros_value(value, f"{where}: parameter '{key}'")
    return _as_schema_type(schema[key], value) if key in schema else value
