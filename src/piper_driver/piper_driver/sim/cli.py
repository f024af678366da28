"""``piper-sim``: a simulated Piper on a CAN bus, until SIGINT/SIGTERM.

``--slcan PATH`` creates a pseudo-terminal speaking SLCAN with a symlink at PATH (open it with
python-can's ``slcan`` interface, or the vendor SDK with bustype ``slcan``); ``--interface`` and
``--channel`` put the arm on any python-can bus instead. SIGUSR1 withholds feedback (the arm
"goes quiet") and SIGUSR2 brings it back, for fault tests.
"""
from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading
from collections.abc import Sequence
from typing import TextIO

import can

from piper_driver.limits import DOF, JOINT_NAMES
from piper_driver.sim.device import SimConfig, SimulatedPiper
from piper_driver.sim.leader import LeaderConfig, ScriptedLeader
from piper_driver.sim.link import CanBusLink, FrameLink, RawFrame
from piper_driver.sim.model import ModelConfig
from piper_driver.sim.runner import SimRunner, TraceSink
from piper_driver.sim.slcan import SlcanServer


def _positions(text: str) -> tuple[float, ...]:
    values = tuple(float(v) for v in text.split(","))
    if len(values) != DOF:
        raise argparse.ArgumentTypeError(f"need {DOF} comma-separated values "
                                         f"({', '.join(JOINT_NAMES)})")
    return values


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="piper-sim", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--slcan", metavar="PATH", help="create an SLCAN pty, symlinked at PATH")
    where.add_argument("--interface", help="python-can interface to join (e.g. socketcan)")
    p.add_argument("--channel", default="vcan0", help="channel for --interface (default vcan0)")
    p.add_argument("--feedback-hz", type=float, default=200.0, help="0x2A1-0x2A8 rate")
    p.add_argument("--driver-info-hz", type=float, default=200.0,
                   help="0x251-0x256 rate (0 = off)")
    p.add_argument("--low-speed-hz", type=float, default=10.0, help="0x261-0x266 rate (0 = off)")
    p.add_argument("--enabled", action="store_true",
                   help="start with motors enabled in CAN control, MOVE J")
    p.add_argument("--initial", type=_positions, default=(0.0,) * DOF, metavar="Q1,..,Q6,G",
                   help="start position (rad x6, gripper m)")
    p.add_argument("--leader", action="store_true",
                   help="add a scripted teleop leader arm; the simulated arm follows it")
    p.add_argument("--leader-period", type=float, default=6.0, help="leader motion loop (s)")
    p.add_argument("--trace", type=argparse.FileType("w", 1), metavar="FILE",
                   help="write every frame received from the bus as 'wall_time,id,data' lines")
    p.add_argument("--garbage-hz", type=float, default=0.0,
                   help="inject frames a receiver must reject (unknown id, short, extended)")
    p.add_argument("--realtime-priority", type=int, default=0, metavar="N",
                   help="SCHED_FIFO priority for the simulator's threads (0 = normal), so the "
                        "emulated arm keeps its 200 Hz on a loaded machine as hardware would")
    p.add_argument("--log-level", default="WARNING")
    return p


def _trace_sink(out: TextIO) -> TraceSink:
    lock = threading.Lock()

    def write(t: float, raw: RawFrame) -> None:
        with lock:
            out.write(f"{t:.6f},{raw.can_id:03X},{raw.data.hex().upper()}\n")

    return write


def _open_link(args: argparse.Namespace) -> tuple[FrameLink, str]:
    """The link and a description of where it is."""
    if args.slcan:
        server = SlcanServer(args.slcan)
        return server, f"SLCAN device at {args.slcan} -> {server.device}"
    bus = can.Bus(interface=args.interface, channel=args.channel)
    return CanBusLink(bus), f"{args.interface} bus {args.channel}"


def main(argv: Sequence[str] | None = None) -> None:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(), format="piper-sim %(levelname)s %(message)s")
    try:
        config = SimConfig(args.feedback_hz, args.driver_info_hz, args.low_speed_hz,
                           ModelConfig(initial=args.initial, enabled=args.enabled or args.leader,
                                       follower=args.leader))
        leader = ScriptedLeader(LeaderConfig(args.leader_period)) if args.leader else None
        device = SimulatedPiper(config)
        # Handlers before the device appears: whoever sees it appear may signal at once.
        stop = threading.Event()
        signal.signal(signal.SIGINT, lambda *_: stop.set())
        signal.signal(signal.SIGTERM, lambda *_: stop.set())
        signal.signal(signal.SIGUSR1, lambda *_: setattr(device, "paused", True))
        signal.signal(signal.SIGUSR2, lambda *_: setattr(device, "paused", False))
        link, where = _open_link(args)
    except (ValueError, OSError, can.CanError) as e:
        print(f"error: {e}", file=sys.stderr, flush=True)
        sys.exit(2)
    trace = _trace_sink(args.trace) if args.trace else None
    with SimRunner(device, link, leader=leader, trace=trace, garbage_hz=args.garbage_hz,
                   realtime_priority=args.realtime_priority) as runner:
        print(f"piper-sim: {where}, feedback {args.feedback_hz:g} Hz"
              f"{', scripted leader' if leader else ''}", flush=True)
        while not stop.wait(0.2):
            pass
    if args.trace:
        args.trace.close()
    counters = device.counters
    print(f"piper-sim: stopped; received {sum(counters.received.values())} frames, "
          f"ignored {sum(counters.unknown.values())} unknown and "
          f"{sum(counters.malformed.values())} malformed; {runner.late_ticks} late feedback "
          f"ticks skipped", flush=True)
