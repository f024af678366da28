"""Teleop observer: the leader arm's joint control frames as action labels.

In master-slave teleop the leader (teaching) arm puts joint targets 0x155-0x157 and gripper
targets 0x159 on the bus and the follower obeys them. The driver never receives its own frames
back, so any such frame it sees comes from another master: it is decoded into a leader sample,
and while they keep coming teleop counts as active and the driver must not command.
"""
from __future__ import annotations

import math

from piper_driver.assembly import CycleAssembler, JointSample
from piper_driver.protocol import Frame, GripperCommand, JointCommand


class LeaderObserver:
    """Leader joint samples from complete 0x155-0x157 triples; gripper from the latest 0x159."""

    def __init__(self, timeout_s: float = 0.5) -> None:
        if timeout_s <= 0:
            raise ValueError(f"teleop timeout must be > 0 s, got {timeout_s}")
        self._timeout = timeout_s
        self._cycle: CycleAssembler[tuple[float, float]] = CycleAssembler(3)
        self._gripper = math.nan  # unknown until the leader sends a gripper target
        self._last_seen = -math.inf
        self.frames = 0

    def active(self, now: float) -> bool:
        """A leader frame arrived within the timeout (monotonic seconds)."""
        return now - self._last_seen <= self._timeout

    def add(self, frame: Frame, stamp: float, now: float) -> JointSample | None:
        if isinstance(frame, GripperCommand):
            self._gripper = frame.position
        elif not isinstance(frame, JointCommand):
            return None
        self.frames += 1
        self._last_seen = now
        if isinstance(frame, GripperCommand):
            return None
        done = self._cycle.add(frame.pair, (frame.first, frame.second), stamp)
        if done is None:
            return None
        values, first = done
        return JointSample((*values[0], *values[1], *values[2], self._gripper), first, now)
