"""Start-up and shutdown shared by every node executable of the suite."""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Callable, Sequence

import rclpy
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from audio_vla_core.dds import apply_default_profile
from audio_vla_core.errors import AudioVlaError

EXIT_CONFIG_ERROR = 2
_STOP_POLL_S = 0.1


def run_node(
    node_factory: Callable[[], Node],
    args: Sequence[str] | None = None,
    executor_factory: Callable[[], Executor] = SingleThreadedExecutor,
) -> int:
    """Run one node until SIGINT / SIGTERM and return the process exit code.

    The signals only set a flag: the spin loop ends between callbacks and the node is destroyed
    while its context is still valid, so its final log lines and files are complete. A
    configuration or device error raised while the node is built is one line on stderr and exit
    code 2, never a traceback: the launcher shows that line when it reports the exit.
    """
    apply_default_profile()
    stop = threading.Event()
    previous = {s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)}
    rclpy.init(
        args=list(args) if args is not None else None,
        signal_handler_options=SignalHandlerOptions.NO,
    )
    node: Node | None = None
    try:
        node = node_factory()
        executor = executor_factory()
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=_STOP_POLL_S)
    except ExternalShutdownException:
        pass
    except AudioVlaError as e:
        print(f"error: {e}", file=sys.stderr, flush=True)
        return EXIT_CONFIG_ERROR
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0


def node_main(
    node_factory: Callable[[], Node],
    executor_factory: Callable[[], Executor] = SingleThreadedExecutor,
) -> Callable[[], None]:
    """Build the ``main()`` a console-script entry point calls."""

    def main() -> None:
        sys.exit(run_node(node_factory, args=sys.argv, executor_factory=executor_factory))

    return main
