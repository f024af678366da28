"""Command lines and probes shared by the TCR process tests."""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray

from audio_vla_core.ros import qos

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


def diagnostics_of(probe: Any, prefix: str) -> Callable[[], dict[str, Any] | None]:
    """A function giving the newest diagnostic status whose name starts with ``prefix``, as a
    dict of its level, message and values."""
    received = probe.subscribe(DiagnosticArray, "/diagnostics", qos.DIAGNOSTICS)

    def latest() -> dict[str, Any] | None:
        for array in reversed(list(received.messages)):
            for status in array.status:
                if status.name.startswith(prefix):
                    return {
                        "level": status.level,
                        "message": status.message,
                        **{kv.key: kv.value for kv in status.values},
                    }
        return None

    return latest
