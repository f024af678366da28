"""`audio-vla up PROFILE`: run a launch profile's nodes until Ctrl-C, --duration or a crash."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from audio_vla_core.errors import ConfigError
from audio_vla_core.launch.profile import find_workspace, load_profile
from audio_vla_core.launch.supervisor import Supervisor


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "up",
        help="start the nodes of a launch profile",
        description="Start every node a profile in ros2_ws/launch/ lists, each as its own process "
        "with its params file, on the profile's isolated ROS graph. Ctrl-C stops all within 5 s.",
    )
    p.add_argument("profile", help="profile name (ros2_ws/launch/NAME.yaml) or path to a YAML file")
    p.add_argument("--duration", type=float, metavar="S", help="stop after S seconds")
    add_overrides(p)
    p.add_argument("--workspace", type=Path, help="the ros2_ws folder (default: found from here)")
    p.add_argument("--list", action="store_true", help="print the profile's nodes and exit")
    p.set_defaults(func=run)


def add_overrides(p: argparse.ArgumentParser) -> None:
    """``--set NODE.PARAM=VALUE``, for every command that starts a profile."""
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NODE.PARAM=VALUE",
        help="override a node parameter (VALUE in YAML syntax); repeatable",
    )


def run(args: argparse.Namespace) -> int:
    workspace = args.workspace or find_workspace()
    profile = load_profile(args.profile, workspace, args.set)
    if args.list:
        print(f"{profile.name}: {profile.description}")
        for spec in profile.nodes:
            print(
                f"  {spec.name}: {spec.package}/{spec.executable} ns={spec.namespace}"
                + (" respawn" if spec.respawn else "")
            )
        return 0
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise ConfigError(
            f"--duration must be a finite number of seconds > 0, got {args.duration:g}"
        )
    return Supervisor(profile).run(args.duration)
