"""Decode throughput and receive-thread CPU share of the driver on a full-rate Piper bus.

1. Pure decoding (typed frames + joint-state assembly) of the arm's real frame mix, one thread,
   against the vendor SDK's parser (``C_PiperParserV2.DecodeMessage``) on the same frames.
2. The driver's receive thread on python-can ``virtual`` fed at 3,000 and 7,500 frames/s
   (the arm's own feedback is ~2,860/s; 1 Mbit/s tops out near 8,000 8-byte frames/s).
3. The same over SLCAN from ``piper-sim`` in another process (python-can's slcan reader included).

Run: .venv/bin/python bench/piper_driver/bench_decode.py
"""
from __future__ import annotations

import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import can
from _common import thread_cpu_s
from piper_sdk.piper_msgs.msg_v2 import PiperMessage
from piper_sdk.protocol.protocol_v2.piper_protocol_v2 import C_PiperParserV2

from piper_driver.arm import BusConfig, PiperArm
from piper_driver.assembly import JointSample
from piper_driver.feedback import FeedbackTracker
from piper_driver.protocol import decode_frame, joint_command_frames
from piper_driver.sim.device import SimConfig, SimulatedPiper
from piper_driver.sim.link import RawFrame
from piper_driver.sim.model import ModelConfig

WINDOW_S = 4.0


def arm_traffic(seconds: float = 1.0) -> list[can.Message]:
    """One second of what the arm puts on the bus, with the joints moving."""
    sim = SimulatedPiper(SimConfig(model=ModelConfig(enabled=True)))
    for frame in joint_command_frames([0.5, 1.0, -1.0, 0.5, 0.5, 0.5]):
        sim.receive(RawFrame(frame.can_id, frame.encode()))
    out = []
    for tick in range(round(seconds * 200)):
        for f in sim.tick(tick * 0.005):
            out.append(can.Message(arbitration_id=f.can_id, data=f.encode(), is_extended_id=False,
                                   timestamp=time.time()))
    return out


def pure_decode(messages: list[can.Message]) -> tuple[float, float]:
    tracker = FeedbackTracker()
    t0 = time.perf_counter()
    rounds = 0
    while time.perf_counter() - t0 < 2.0:
        for m in messages:
            tracker.add(decode_frame(m.arbitration_id, m.data), m.timestamp, 0.0)
        rounds += 1
    ours = rounds * len(messages) / (time.perf_counter() - t0)
    parser, msg = C_PiperParserV2(), PiperMessage()
    t0 = time.perf_counter()
    rounds = 0
    while time.perf_counter() - t0 < 2.0:
        for m in messages:
            parser.DecodeMessage(m, msg)
        rounds += 1
    vendor = rounds * len(messages) / (time.perf_counter() - t0)
    return ours, vendor


def feed(channel: str, messages: list[can.Message], rate: float, stop: threading.Event) -> None:
    bus = can.Bus(interface="virtual", channel=channel)
    per_batch = max(1, round(rate * 0.005))
    due = time.monotonic()
    i = 0
    while not stop.is_set():
        for _ in range(per_batch):
            bus.send(messages[i % len(messages)])
            i += 1
        due += per_batch / rate
        delay = due - time.monotonic()
        if delay > 0:
            time.sleep(delay)
    bus.shutdown()


class CountingArm(PiperArm):
    """The driver's arm with a joint-state callback that only counts (like a cheap publisher)."""

    def __init__(self, config: BusConfig) -> None:
        super().__init__(config, on_state=self._count)
        self.samples = 0

    def _count(self, _sample: JointSample) -> None:
        self.samples += 1

    def measure(self) -> tuple[float, float, float]:
        """(frames/s decoded, joint samples/s, CPU share of one core) over the window."""
        tid = self.thread_id
        assert tid is not None
        frames0, samples0, cpu0 = sum(self.counters.received.values()), self.samples, \
            thread_cpu_s(tid)
        t0 = time.monotonic()
        time.sleep(WINDOW_S)
        span = time.monotonic() - t0
        return ((sum(self.counters.received.values()) - frames0) / span,
                (self.samples - samples0) / span, (thread_cpu_s(tid) - cpu0) / span)


def virtual_bus(messages: list[can.Message], rate: float) -> tuple[float, float, float]:
    channel = f"bench-{rate}"
    arm = CountingArm(BusConfig(interface="virtual", channel=channel))
    arm.start()
    time.sleep(0.2)
    stop = threading.Event()
    feeder = threading.Thread(target=feed, args=(channel, messages, rate, stop), daemon=True)
    feeder.start()
    time.sleep(0.5)
    try:
        return arm.measure()
    finally:
        stop.set()
        feeder.join()
        arm.close()


def slcan_bus() -> tuple[float, float, float]:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "piper"
        sim = subprocess.Popen([str(Path(sys.executable).parent / "piper-sim"), "--slcan",
                                str(path)], stdout=subprocess.DEVNULL)
        try:
            while not path.exists():
                time.sleep(0.05)
            arm = CountingArm(BusConfig(interface="slcan", channel=str(path)))
            arm.start()
            time.sleep(1.0)
            try:
                return arm.measure()
            finally:
                arm.close()
        finally:
            sim.terminate()
            sim.wait()


def main() -> None:
    messages = arm_traffic()
    print(f"arm traffic: {len(messages)} frames per second of feedback "
          f"({len({m.arbitration_id for m in messages})} ids)")
    ours, vendor = pure_decode(messages)
    print(f"\n1. pure decode, one thread: {ours:,.0f} frames/s "
          f"(vendor SDK parser {vendor:,.0f} frames/s, ratio {ours / vendor:.2f}x)")
    print(f"   at the arm's {len(messages):,} frames/s that is "
          f"{100 * len(messages) / ours:.1f} % of one core")
    print("\n2. receive thread on python-can virtual (decode + counters + assembly + callback)")
    for rate in (3000.0, 7500.0):
        frames, samples, cpu = virtual_bus(messages, rate)
        print(f"   offered {rate:,.0f}/s: decoded {frames:,.0f} frames/s, {samples:.0f} joint "
              f"samples/s, CPU {100 * cpu:.1f} % of one core")
    frames, samples, cpu = slcan_bus()
    print("\n3. receive thread on SLCAN from piper-sim (another process), python-can slcan reader")
    print(f"   decoded {frames:,.0f} frames/s, {samples:.0f} joint samples/s, "
          f"CPU {100 * cpu:.1f} % of one core")


if __name__ == "__main__":
    main()
