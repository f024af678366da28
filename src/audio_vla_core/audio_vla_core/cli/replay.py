"""`audio-vla replay BAG`: publish a recorded episode into the running graph, on its timing."""

from __future__ import annotations

import argparse
import re
import signal
import threading
import time
from pathlib import Path

from audio_vla_core.errors import ConfigError

SETTLE_S = 0.5
DEVICE = re.compile(r"cpu|cuda(:\d+)?")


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
    evaluation = p.add_argument_group(
        "open-loop evaluation (no ROS graph)",
        "With --evaluate, the policy runs on every 25 Hz step of the bag's recorded observations "
        "instead; per-joint L1 against the recorded leader actions is printed and written with "
        "a plot to --out.",
    )
    evaluation.add_argument("--evaluate", type=Path, metavar="CHECKPOINT",
                            help="checkpoint directory to evaluate")
    evaluation.add_argument("--out", type=Path, metavar="DIR",
                            help="results folder (default runs/eval/<bag name>)")
    evaluation.add_argument("--device", default="cpu", help="cpu | cuda | cuda:N")
    evaluation.add_argument("--batch-size", type=int, default=8, metavar="N")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.evaluate is not None:
        return run_evaluation(args)
    return run_replay(args)


def run_evaluation(args: argparse.Namespace) -> int:
    import json

    from rich.console import Console
    from rich.table import Table

    from audio_vla_core.model.policy import Policy
    from audio_vla_core.replay.evaluate import evaluate, plot

    if args.batch_size < 1:
        raise ConfigError(f"--batch-size must be >= 1, got {args.batch_size}")
    if not args.bag.is_dir():
        raise ConfigError(f"{args.bag} is not a bag folder")
    out = args.out or Path("runs") / "eval" / args.bag.name
    console = Console()
    policy = Policy.from_checkpoint(args.evaluate, _device(args.device))
    with console.status("evaluating") as status:
        result = evaluate(args.bag, policy, batch_size=args.batch_size,
                          progress=lambda i, n: status.update(f"evaluating: step {i} of {n}"))
    out.mkdir(parents=True, exist_ok=True)
    summary = {"checkpoint": str(args.evaluate), **result.as_dict()}
    (out / "evaluation.json").write_text(json.dumps(summary, indent=2) + "\n")
    plot(result, out / "trajectories.png")
    table = Table(title=f"{args.bag.name}: {len(result)} steps, chunks of "
                        f"{result.predicted.shape[1]}")
    table.add_column("joint")
    table.add_column("L1 over the chunk", justify="right")
    table.add_column("L1 of its first action", justify="right")
    table.add_column("holding still (baseline)", justify="right")
    for name, chunk, first, hold in zip(result.joint_names, result.per_joint_l1(),
                                        result.first_action_l1(), result.hold_l1(), strict=True):
        unit = "m" if name == "gripper" else "rad"
        table.add_row(name, f"{chunk:.4f} {unit}", f"{first:.4f} {unit}", f"{hold:.4f} {unit}")
    console.print(table)
    console.print(f"{result.wall_s:.1f} s for {len(result) * result.step_s:.1f} s of episode "
                  f"({result.realtime_factor:.1f}x real time); wrote {out}/evaluation.json "
                  f"and {out}/trajectories.png")
    return 0


def _device(name: str):
    """``--device`` as a torch device this machine has."""
    import torch

    if not DEVICE.fullmatch(name):
        raise ConfigError(f"--device must be cpu, cuda or cuda:N, got {name!r}")
    device = torch.device(name)
    if device.type == "cuda" and (device.index or 0) >= torch.cuda.device_count():
        raise ConfigError(f"--device {name}: this machine has {torch.cuda.device_count()} GPU(s)")
    return device


def run_replay(args: argparse.Namespace) -> int:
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
