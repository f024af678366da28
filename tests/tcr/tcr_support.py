"""Command lines and probes shared by the TCR process tests."""

from __future__ import annotations

import sys

# A node's console-script main, run by this interpreter (works before and after the
# executables are installed).
NODE_SCRIPT = "from audio_vla_core.nodes.{module} import main; main()"

# The `audio-vla` CLI's own main(), with the TCR subcommands listed if cli/main.py does not list
# them yet, so its argument parsing and error handling are the ones under test.
CLI_SCRIPT = """
import sys
from audio_vla_core.cli import main as cli
cli.COMMANDS.setdefault("tcr", ("tcr", "score a run with the Task Completion Rate"))
cli.COMMANDS.setdefault("report", ("report", "success rate and TCR from bags"))
sys.exit(cli.main(sys.argv[1:]))
"""


def node_cmd(module: str, *params: str, extra: tuple[str, ...] = ()) -> list[str]:
    """``node_cmd("scale", "port:=/dev/x")`` -> the command line of that node."""
    args = [a for p in params for a in ("-p", p)]
    return [sys.executable, "-c", NODE_SCRIPT.format(module=module), "--ros-args", *args, *extra]


def cli_cmd(*args: str) -> list[str]:
    return [sys.executable, "-c", CLI_SCRIPT, *args]
