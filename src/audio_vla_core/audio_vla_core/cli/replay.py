"""`audio-vla replay BAG`: publish a recorded episode into the running graph, on its timing."""

from __future__ import annotations

import argparse
import signal
import threading
import time
from pathlib import Path

from audio_vla_core.errors import ConfigError

SETTLE_S = 0.5


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "replay",
        help="publish a recorded bag into the running graph",
        description="Publish a bag's messages, serialized as recorded, with their recorded timing "
        "(scaled by --rate), and /clock with the bag time for nodes run with use_sim_time.",
    )
    p.add_argument("bag", type=Path, help="bag folder")
    p.add_argument("--rate", type=float, default=1.0, help="playback speed (2 = twice as fast)")
    p.add_argument("--topics", nargs="+", metavar="TOPIC", help="only these topics")
    p.add_argument("--loop", action="store_true", help="start over at the end until Ctrl-C")
    p.add_argument("--no-clock", action="store_true", help="do not publish /clock")
    p.add_argument(
        "--wait",
        type=float,
        default=2.0,
        metavar="S",
        help="wait up to S s for every topic to have a subscriber before starting",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import rclpy
    from rclpy.duration import Duration
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    from rosgraph_msgs.msg import Clock

    from audio_vla_core.dds import apply_default_profile
    from audio_vla_core.replay.player import messages, play, topics
    from audio_vla_core.ros.message_types import message_class

    if args.rate <= 0:
        raise ConfigError(f"--rate must be > 0, got {args.rate:g}")
    available = {t.name: t for t in topics(args.bag)}
    selected = list(args.topics or available)
    unknown = [t for t in selected if t not in available]
    if unknown:
        raise ConfigError(
            f"{args.bag} has no topic {', '.join(unknown)}; it has {', '.join(sorted(available))}"
        )
    apply_default_profile()
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = Node("replay")
    publishers = {}
    for name in selected:
        t = available[name]
        qos = QoSProfile(
            depth=100,
            reliability=ReliabilityPolicy.RELIABLE if t.reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL
            if t.transient_local
            else DurabilityPolicy.VOLATILE,
        )
        publishers[name] = node.create_publisher(message_class(t.type), name, qos)
    clock_pub = None if args.no_clock else node.create_publisher(Clock, "/clock", 10)

    waited = [*publishers.values(), *([clock_pub] if clock_pub else [])]
    deadline = time.monotonic() + args.wait
    while time.monotonic() < deadline and not all(p.get_subscription_count() for p in waited):
        time.sleep(0.05)
    if all(p.get_subscription_count() for p in waited):
        # A publisher sees a subscriber before that subscriber has matched the publisher; what
        # is sent in between is lost. Give discovery time to finish on both sides.
        time.sleep(SETTLE_S)

    def publish_clock(t_ns: int) -> None:
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(t_ns, 1_000_000_000)
        clock_pub.publish(msg)

    try:
        while not stop.is_set():
            count, wall = play(
                messages(args.bag, selected),
                lambda r: publishers[r.topic].publish(r.data),
                rate=args.rate,
                clock=publish_clock if clock_pub else None,
                should_stop=stop.is_set,
            )
            print(f"replayed {count} messages of {len(selected)} topics in {wall:.2f} s")
            if not args.loop:
                break
    finally:
        # Reliable samples still in flight are lost if the publisher goes away first.
        for publisher in publishers.values():
            publisher.wait_for_all_acked(Duration(seconds=2))
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
