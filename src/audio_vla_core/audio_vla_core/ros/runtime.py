"""Start-up and shutdown shared by every node executable of the suite."""
from __future__ import annotations

import sys
from collections.abc import Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

from audio_vla_core.dds import apply_default_profile
from audio_vla_core.errors import AudioVlaError

EXIT_CONFIG_ERROR = 2


def run_node(node_factory: Callable[[], Node], args: Sequence[str] | None = None) -> int:
    """Run one node until Ctrl-C / SIGTERM and return the process exit code.

    A configuration or device error raised while the node is built is one line on stderr and
    exit code 2, never a traceback: the launcher shows that line when it reports the exit.
    """
    apply_default_profile()
    rclpy.init(args=list(args) if args is not None else None)
    node: Node | None = None
    try:
        node = node_factory()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except AudioVlaError as e:
        print(f"error: {e}", file=sys.stderr, flush=True)
        return EXIT_CONFIG_ERROR
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def node_main(node_factory: Callable[[], Node]) -> Callable[[], None]:
    """Build the ``main()`` a console-script entry point calls."""

    def main() -> None:
        sys.exit(run_node(node_factory, args=sys.argv))

    return main
