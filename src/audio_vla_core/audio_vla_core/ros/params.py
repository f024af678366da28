"""ROS parameters -> one frozen, validated config dataclass per node.

Every field of the dataclass is declared as a parameter with its default; values from params
files and ``-p`` overrides are type-checked here (an int where a float is wanted is accepted),
and an override naming no field is an error, so a typo in a params file is caught instead of
silently ignored.
"""

from __future__ import annotations

import dataclasses
import typing
from typing import Any, TypeVar

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.node import Node
from rclpy.parameter import Parameter

from audio_vla_core.errors import ConfigError

C = TypeVar("C")

# Parameters every rclpy node has, which a params file may set without a matching field.
_BUILTIN = {"use_sim_time", "start_type_description_service"}

_SCALARS: dict[type, str] = {bool: "a bool", int: "an integer", float: "a number", str: "a string"}


def _coerce(value: Any, kind: Any, where: str) -> Any:
    origin = typing.get_origin(kind)
    if origin in (list, tuple):
        item = typing.get_args(kind)[0]
        if not isinstance(value, (list, tuple)):
            raise ConfigError(
                f"{where} must be a list of {_SCALARS[item].split(' ', 1)[1]}s, got {value!r}"
            )
        try:
            items = [_coerce(v, item, where) for v in value]
        except ConfigError:
            raise ConfigError(
                f"{where} must be a list of {_SCALARS[item].split(' ', 1)[1]}s, got {list(value)!r}"
            ) from None
        return tuple(items) if origin is tuple else items
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if kind in _SCALARS and (type(value) is kind):
        return value
    raise ConfigError(f"{where} must be {_SCALARS.get(kind, kind)}, got {value!r}")


def _declared_default(kind: Any, default: Any) -> Any:
    # rclpy cannot infer the type of an empty array; hand it the typed empty value instead.
    if typing.get_origin(kind) in (list, tuple) and not default:
        item = typing.get_args(kind)[0]
        return {
            str: Parameter.Type.STRING_ARRAY,
            float: Parameter.Type.DOUBLE_ARRAY,
            int: Parameter.Type.INTEGER_ARRAY,
            bool: Parameter.Type.BOOL_ARRAY,
        }[item]
    return list(default) if isinstance(default, tuple) else default


def _default(field: dataclasses.Field) -> Any:
    if field.default is not dataclasses.MISSING:
        return field.default
    if field.default_factory is not dataclasses.MISSING:
        return field.default_factory()
    raise TypeError(f"config field {field.name!r} needs a default to be a ROS parameter")


def declare_config(node: Node, config_type: type[C]) -> C:
    """Declare one parameter per field of ``config_type`` and return the validated config."""
    hints = typing.get_type_hints(config_type)
    values: dict[str, Any] = {}
    for field in dataclasses.fields(config_type):
        kind = hints[field.name]
        where = f"parameter '{field.name}' of node '{node.get_name()}'"
        declared = _declared_default(kind, _default(field))
        # A typed empty array cannot be dynamically typed; rclpy checks its type itself.
        descriptor = ParameterDescriptor(dynamic_typing=not isinstance(declared, Parameter.Type))
        try:
            param = node.declare_parameter(field.name, declared, descriptor)
        except InvalidParameterTypeException as e:
            raise ConfigError(f"{where} has the wrong type: {e}") from e
        value = _default(field) if param.value is None else param.value
        values[field.name] = _coerce(value, kind, where)

    overrides = getattr(node, "_parameter_overrides", {})
    unknown = sorted(set(overrides) - set(values) - _BUILTIN)
    if unknown:
        raise ConfigError(
            f"node '{node.get_name()}' has no parameter {', '.join(map(repr, unknown))}; "
            f"known: {', '.join(sorted(values))}"
        )
    try:
        return config_type(**values)
    except (ValueError, TypeError) as e:
        raise ConfigError(f"node '{node.get_name()}': {e}") from e
