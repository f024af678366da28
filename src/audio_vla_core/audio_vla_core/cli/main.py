"""`audio-vla`: one command line for the suite; each subcommand lives in its own module.

Subcommand modules are imported only when their name is on the command line, so heavy
dependencies (torch, OpenCV) never slow down `audio-vla up` or `--help`.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from audio_vla_core.errors import AudioVlaError

# subcommand -> (module under audio_vla_core.cli, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "up": ("up", "start the nodes of a launch profile (ros2_ws/launch/PROFILE.yaml)"),
    "doctor": ("doctor", "check what works on this machine for a profile"),
    "model": ("model", "inspect model presets (parameters, FLOPs)"),
    "record": ("record", "record teleoperated demonstrations, one bag per episode"),
    "bag": ("bag", "inspect, check and recover recorded bags"),
    "replay": ("replay", "publish a recorded bag into the running graph"),
    "tcr": ("tcr", "score a run with the Task Completion Rate (whiteboard, scale)"),
    "report": ("report", "success rate and TCR per method, task and condition from bags"),
    "train": ("train", "train the policy from recorded episodes"),
    "export": ("export", "export recorded episodes to other dataset formats"),
}


def build_parser(command: str | None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="audio-vla", description="Audio-VLA node suite: launch, record, train, replay, score."
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, (module, help_text) in COMMANDS.items():
        if name == command:
            importlib.import_module(f"audio_vla_core.cli.{module}").add_parser(sub)
        else:
            sub.add_parser(name, help=help_text, add_help=False)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(command if command in COMMANDS else None)
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except AudioVlaError as e:
        print(f"audio-vla {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
