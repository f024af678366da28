"""The simulated Piper as the bus sees it: control frames in, feedback frames out at 200 Hz."""
from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass, field

from piper_driver.errors import MalformedFrameError, UnknownFrameError
from piper_driver.limits import ARM_JOINTS
from piper_driver.protocol import (
    ArmStatus,
    DriverHighSpeed,
    DriverLowSpeed,
    DriverStatus,
    EndPoseRyRz,
    EndPoseXY,
    EndPoseZRx,
    Frame,
    GripperFeedback,
    JointFeedback,
    decode_frame,
)
from piper_driver.sim.kinematics import end_pose
from piper_driver.sim.link import RawFrame
from piper_driver.sim.model import ArmModel, ModelConfig
from piper_driver.stats import FrameCounters, ThrottledLog

log = logging.getLogger(__name__)

_GRIPPER_ZEROED = 0x80
_MAX_DT = 0.1  # the longest single advance: a longer stall is caught up in several
# A stall (the machine busy, a GC pause) is caught up, so simulated time and its stamps stay
# with the wall clock and the nodes downstream never see stale inputs for good; beyond this
# much the time is lost (``lost_s``): the simulation then lags, as a slow one does.
MAX_CATCH_UP_S = 1.0


@dataclass(frozen=True)
class SimConfig:
    feedback_hz: float = 200.0  # 0x2A1-0x2A8
    driver_info_hz: float = 200.0  # 0x251-0x256; 0 turns them off
    low_speed_hz: float = 10.0  # 0x261-0x266; 0 turns them off
    model: ModelConfig = field(default_factory=ModelConfig)

    def __post_init__(self) -> None:
        if self.feedback_hz <= 0:
            raise ValueError(f"feedback rate must be > 0 Hz, got {self.feedback_hz}")
        for name in ("driver_info_hz", "low_speed_hz"):
            rate = getattr(self, name)
            if rate < 0 or rate > self.feedback_hz:
                raise ValueError(f"{name} must be in 0..{self.feedback_hz}, got {rate}")

    def every(self, rate: float) -> int:
        """Feedback ticks between two frames of a slower group (0 = never)."""
        return round(self.feedback_hz / rate) if rate else 0


class SimulatedPiper:
    """Thread-unsafe core; ``SimRunner`` serialises ``receive`` and ``tick``."""

    def __init__(self, config: SimConfig | None = None) -> None:
        self.config = config or SimConfig()
        self.model = ArmModel(self.config.model)
        self.counters = FrameCounters()
        self.paused = False  # feedback withheld: what the driver sees when the arm goes quiet
        self._ticks = 0
        self._last: float | None = None
        self.lost_s = 0.0
        self._throttle = ThrottledLog(log)

    def receive(self, raw: RawFrame) -> None:
        """Decode and act on one frame from the bus; bad frames are counted and logged."""
        try:
            if raw.extended or raw.remote:
                raise UnknownFrameError(raw.can_id)
            frame = decode_frame(raw.can_id, raw.data)
        except UnknownFrameError as e:
            self.counters.unknown[raw.can_id] += 1
            self._throttle.warning(("unknown", raw.can_id), f"sim ignored {e}")
            return
        except MalformedFrameError as e:
            self.counters.malformed[raw.can_id] += 1
            self._throttle.warning(("malformed", raw.can_id), f"sim ignored {e}")
            return
        self.counters.received[raw.can_id] += 1
        self.model.apply(frame)

    def apply_leader(self, frames: Sequence[Frame]) -> None:
        for frame in frames:
            self.model.apply(frame, from_leader=True)

    def tick(self, now: float) -> list[Frame]:
        """Advance the physics to ``now`` (monotonic s) and return the feedback frames due."""
        if self._last is not None:
            behind = now - self._last
            if behind > MAX_CATCH_UP_S:
                self.lost_s += behind - MAX_CATCH_UP_S
                behind = MAX_CATCH_UP_S
            while behind > 1e-9:
                dt = min(behind, _MAX_DT)
                self.model.advance(dt)
                behind -= dt
        self._last = now
        self._ticks += 1
        if self.paused:
            return []
        frames = self._feedback()
        for every, group in ((self.config.every(self.config.driver_info_hz), self._high_speed),
                             (self.config.every(self.config.low_speed_hz), self._low_speed)):
            if every and self._ticks % every == 0:
                frames.extend(group())
        return frames

    def _feedback(self) -> list[Frame]:
        m = self.model
        q = m.positions
        x, y, z, rx, ry, rz = end_pose(q[:ARM_JOINTS])
        gripper_status = (DriverStatus.ENABLED if m.enabled[-1] else 0) | _GRIPPER_ZEROED
        return [
            ArmStatus(m.ctrl_mode, m.arm_state, m.move_mode, 0, 0 if m.at_target else 1, 0,
                      m.limit_errors),
            EndPoseXY(x, y), EndPoseZRx(z, rx), EndPoseRyRz(ry, rz),
            JointFeedback(0, q[0], q[1]), JointFeedback(1, q[2], q[3]),
            JointFeedback(2, q[4], q[5]),
            GripperFeedback(q[6], 0.0, gripper_status),
        ]

    def _high_speed(self) -> list[Frame]:
        m = self.model
        return [DriverHighSpeed(j + 1, m.velocities[j], 0.0, round(m.positions[j] * 1000.0))
                for j in range(ARM_JOINTS)]

    def _low_speed(self) -> list[Frame]:
        m = self.model
        return [DriverLowSpeed(j + 1, 24.0, 35, 30, DriverStatus.ENABLED if m.enabled[j] else 0,
                               0.0) for j in range(ARM_JOINTS)]
