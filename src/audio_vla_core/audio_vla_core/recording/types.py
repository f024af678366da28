"""Message definitions and hashes for bag schemas: the standard Jazzy types plus the suite's
own interfaces, read from the .msg files the interface package installs."""

from __future__ import annotations

import functools
import os
import sys
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from audio_vla_core.errors import ConfigError

OWN_PACKAGES = ("audio_vla_msgs",)


def _share_dirs() -> list[Path]:
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return [Path(p) / "share" for p in (*prefixes, sys.prefix)]


@functools.cache
def typestore() -> Typestore:
    """Jazzy's types and every message of the suite's interface packages."""
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for package in OWN_PACKAGES:
        folder = next(
            (d / package / "msg" for d in _share_dirs() if (d / package / "msg").is_dir()), None
        )
        if folder is None:
            raise ConfigError(f"interface package {package} is not installed; run `make setup`")
        for msg in sorted(folder.glob("*.msg")):
            types.update(get_types_from_msg(msg.read_text(), f"{package}/msg/{msg.stem}"))
    store.register(types)
    return store


def definition(type_name: str) -> str:
    """The ``ros2msg`` schema text: the type's definition followed by its dependencies."""
    try:
        return typestore().generate_msgdef(type_name, ros_version=2)[0]
    except KeyError as e:
        raise ConfigError(
            f"unknown message type {type_name!r}: no definition to record it with"
        ) from e


def type_hash(type_name: str) -> str:
    return typestore().hash_rihs01(type_name)
