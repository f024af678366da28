"""Runs a simulated Piper over a link: a receive thread and a feedback thread at the arm's rate."""
from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

from piper_driver.protocol import Frame
from piper_driver.realtime import use_realtime_priority
from piper_driver.sim.device import SimulatedPiper
from piper_driver.sim.leader import ScriptedLeader
from piper_driver.sim.link import FrameLink, RawFrame

log = logging.getLogger(__name__)

TraceSink = Callable[[float, RawFrame], None]


def _raw(frame: Frame) -> RawFrame:
    return RawFrame(frame.can_id, frame.encode())


class SimRunner:
    """``start()`` begins feedback; ``close()`` stops both threads and closes the link."""

    def __init__(self, device: SimulatedPiper, link: FrameLink, *,
                 leader: ScriptedLeader | None = None, trace: TraceSink | None = None,
                 garbage_hz: float = 0.0, realtime_priority: int = 0) -> None:
        self.device = device
        self.link = link
        self.leader = leader
        self.garbage_hz = garbage_hz
        self.realtime_priority = realtime_priority  # hardware keeps time on a busy machine too
        self._trace = trace
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self.ticks = 0
        self.late_ticks = 0

    def start(self) -> None:
        if self._threads:
            return
        self._threads = [threading.Thread(target=self._receive, name="sim-rx", daemon=True),
                         threading.Thread(target=self._feedback, name="sim-tx", daemon=True)]
        for thread in self._threads:
            thread.start()

    def close(self) -> None:
        """Stop the threads and close the link; safe to call twice."""
        if self._stop.is_set():
            return
        self._stop.set()
        for thread in self._threads:
            thread.join(timeout=2.0)
        self.link.close()

    def __enter__(self) -> SimRunner:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _receive(self) -> None:
        use_realtime_priority(self.realtime_priority, "simulator receive")
        while not self._stop.is_set():
            raw = self.link.recv(0.05)
            if raw is None:
                continue
            if self._trace is not None:
                self._trace(time.time(), raw)
            with self._lock:
                self.device.receive(raw)

    def _feedback(self) -> None:
        use_realtime_priority(self.realtime_priority, "simulator feedback")
        period = 1.0 / self.device.config.feedback_hz
        every_garbage = round(self.device.config.feedback_hz / self.garbage_hz) \
            if self.garbage_hz else 0
        start = due = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            leader = self.leader.frames(now - start) if self.leader else []
            with self._lock:
                self.device.apply_leader(leader)
                frames = self.device.tick(now)
            for frame in (*leader, *frames):
                self.link.send(_raw(frame))
            self.ticks += 1
            if every_garbage and self.ticks % every_garbage == 0:
                self.link.send_garbage()
            due += period
            delay = due - time.monotonic()
            if delay < -period:  # fell behind (machine busy): skip, never burst
                self.late_ticks += 1
                due = time.monotonic()
            elif delay > 0:
                self._stop.wait(delay)
