"""ROS 2 launch support for full ROS installs: ``ros2 launch`` on ros2_ws/launch/*.launch.py.

Each ``PROFILE.launch.py`` reads ``PROFILE.yaml`` through this module, so the YAML profile stays
the one source of truth for both launchers. ``launch`` and ``launch_ros`` are not on PyPI, so
this path runs only on a full ROS 2 Jazzy install; `node_action_arguments` (pure) is what the
tests check here.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from audio_vla_core.dds import DEFAULT_PROFILE, PROFILE_ENV
from audio_vla_core.launch.executables import resolve_executable
from audio_vla_core.launch.profile import NodeSpec, Profile, load_profile


def node_action_arguments(spec: NodeSpec) -> dict[str, Any]:
    """Keyword arguments of ``launch_ros.actions.Node`` for one profile entry."""
    return {
        "package": spec.package,
        "executable": spec.executable,
        "name": spec.name,
        "namespace": spec.namespace,
        "parameters": [dict(spec.parameters)],
        "remappings": list(spec.remappings.items()),
        "arguments": list(spec.args),
        "ros_arguments": ["--log-level", spec.log_level],
        "respawn": spec.respawn,
        "respawn_delay": spec.respawn_delay,
        "additional_env": dict(spec.environment),
        "output": "screen",
    }


def process_action_arguments(spec: NodeSpec) -> dict[str, Any]:
    """Keyword arguments of ``launch.actions.ExecuteProcess`` for a plain program
    (``ros: false``), which takes no ``--ros-args``."""
    return {
        "cmd": [resolve_executable(spec), *spec.args],
        "name": spec.name,
        "additional_env": dict(spec.environment),
        "output": "screen",
    }


def profile_defaults(profile: Profile) -> dict[str, str]:
    """Environment defaults the launch file sets when the caller has not: the profile's own
    entries and the packaged DDS profile."""
    return {PROFILE_ENV: str(DEFAULT_PROFILE), **profile.environment}


def generate_profile_launch(launch_file: str) -> Any:
    """The LaunchDescription for the profile YAML beside ``launch_file``."""
    import os
    import tempfile

    from launch import LaunchDescription
    from launch.actions import ExecuteProcess, SetEnvironmentVariable
    from launch_ros.actions import Node

    path = Path(launch_file)
    profile = load_profile(
        str(path.with_name(path.name.removesuffix(".launch.py") + ".yaml")),
        workspace=path.parent.parent,
    )
    actions: list[Any] = [
        SetEnvironmentVariable(key, value)
        for key, value in profile_defaults(profile).items()
        if key not in os.environ
    ]
    run_dir = Path(tempfile.mkdtemp(prefix=f"audio-vla-{profile.name[:64]}-"))  # {run_dir}
    for spec in (s.with_run_dir(run_dir) for s in profile.nodes):
        actions.append(Node(**node_action_arguments(spec)) if spec.ros
                       else ExecuteProcess(**process_action_arguments(spec)))
    return LaunchDescription(actions)
