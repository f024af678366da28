"""Look up message classes by their ROS type name (``pkg/msg/Type``), as the graph reports them."""

from __future__ import annotations

import importlib

from audio_vla_core.errors import ConfigError


def message_class(type_name: str) -> type:
    try:
        package, kind, name = type_name.split("/")
        module = importlib.import_module(f"{package}.{kind}")
        return getattr(module, name)
    except (ValueError, ImportError, AttributeError) as e:
        raise ConfigError(f"unknown message type {type_name!r} (is its package installed?)") from e
