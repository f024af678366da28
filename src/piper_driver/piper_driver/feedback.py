"""The follower arm's state from its feedback frames (0x2A1, 0x2A5-0x2A8, 0x251-0x266)."""
from __future__ import annotations

import math
from collections.abc import Callable

from piper_driver.assembly import CycleAssembler, JointSample
from piper_driver.limits import ARM_JOINTS
from piper_driver.protocol import (
    ArmStatus,
    DriverHighSpeed,
    DriverLowSpeed,
    Frame,
    GripperFeedback,
    JointFeedback,
)

_GRIPPER_SLOT = 3


class FeedbackTracker:
    """Turns feedback frames into joint samples plus the latest status and driver data.

    Positions come only from one complete cycle of 0x2A5-0x2A7 + 0x2A8. Speeds and efforts come
    from the latest driver frames (0x251-0x256 travel on their own schedule), gripper effort from
    0x2A8; before any driver frame has arrived, samples carry no velocities or efforts.
    """

    def __init__(self, generation: int = 0) -> None:
        self.generation = generation
        self._cycle: CycleAssembler[tuple[float, float]] = CycleAssembler(4)
        self._speed = [math.nan] * ARM_JOINTS
        self._effort = [math.nan] * ARM_JOINTS
        self._have_driver_info = False
        self.status: ArmStatus | None = None
        self.driver_enabled: list[bool | None] = [None] * ARM_JOINTS
        self._handlers: dict[type[Frame], Callable[..., JointSample | None]] = {
            JointFeedback: self._joints,
            GripperFeedback: self._gripper,
            DriverHighSpeed: self._high_speed,
            DriverLowSpeed: self._low_speed,
            ArmStatus: self._status,
        }

    @property
    def restarted_cycles(self) -> int:
        return self._cycle.restarted

    @property
    def enabled(self) -> bool | None:
        """All six joint drivers report enabled; None until each has reported once."""
        if any(e is None for e in self.driver_enabled):
            return None
        return all(self.driver_enabled)

    def add(self, frame: Frame, stamp: float, now: float) -> JointSample | None:
        handler = self._handlers.get(type(frame))
        return handler(frame, stamp, now) if handler else None

    def _complete(self, done: tuple[list[tuple[float, float]], float] | None,
                  now: float) -> JointSample | None:
        if done is None:
            return None
        values, stamp = done
        positions = (*values[0], *values[1], *values[2], values[_GRIPPER_SLOT][0])
        if not self._have_driver_info:
            return JointSample(positions, stamp, now, generation=self.generation)
        return JointSample(positions, stamp, now,
                           velocities=(*self._speed, math.nan),
                           efforts=(*self._effort, values[_GRIPPER_SLOT][1]),
                           generation=self.generation)

    def _joints(self, frame: JointFeedback, stamp: float, now: float) -> JointSample | None:
        return self._complete(self._cycle.add(frame.pair, (frame.first, frame.second), stamp), now)

    def _gripper(self, frame: GripperFeedback, stamp: float, now: float) -> JointSample | None:
        return self._complete(
            self._cycle.add(_GRIPPER_SLOT, (frame.position, frame.effort), stamp), now)

    def _high_speed(self, frame: DriverHighSpeed, stamp: float, now: float) -> None:
        self._speed[frame.motor - 1] = frame.speed
        self._effort[frame.motor - 1] = frame.effort
        self._have_driver_info = True

    def _low_speed(self, frame: DriverLowSpeed, stamp: float, now: float) -> None:
        self.driver_enabled[frame.motor - 1] = frame.enabled

    def _status(self, frame: ArmStatus, stamp: float, now: float) -> None:
        self.status = frame
