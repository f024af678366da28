"""The packaged Fast DDS profile, and applying it to this process before rclpy starts."""

from __future__ import annotations

import os
from collections.abc import MutableMapping
from pathlib import Path

PROFILE_ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"
DEFAULT_PROFILE = Path(__file__).with_name("config") / "fastdds_localhost.xml"


def apply_default_profile(environ: MutableMapping[str, str] | None = None) -> str:
    """Point Fast DDS at the packaged profile unless the user chose one; returns the file in use.

    Fast DDS reads the variable when the first participant is created, so this must run before
    ``rclpy.init()``; every node calls it itself, so a node started by hand behaves like one
    started by the launcher.
    """
    env = os.environ if environ is None else environ
    return env.setdefault(PROFILE_ENV, str(DEFAULT_PROFILE))
