"""A scripted leader (teaching) arm: the joint control frames a teleop leader puts on the bus.

The runner emits one set per feedback tick (200 Hz), as a leader arm does.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from piper_driver.limits import DOF
from piper_driver.protocol import Frame, GripperCommand, joint_command_frames

# Mid-workspace pose and swing per joint; centre +- amplitude stays inside the Piper's limits.
_CENTER = (0.0, 1.2, -1.2, 0.0, 0.0, 0.0, 0.035)
_AMPLITUDE = (0.5, 0.3, 0.3, 0.6, 0.4, 0.8, 0.03)


@dataclass(frozen=True)
class LeaderConfig:
    period_s: float = 6.0  # one loop of the demonstration motion
    gripper_effort: float = 1.0

    def __post_init__(self) -> None:
        if self.period_s <= 0:
            raise ValueError(f"leader period must be > 0 s, got {self.period_s}")


class ScriptedLeader:
    """Each joint swings sinusoidally around a mid-workspace pose, well inside the limits."""

    def __init__(self, config: LeaderConfig | None = None) -> None:
        self.config = config or LeaderConfig()

    def position(self, t: float) -> tuple[float, ...]:
        w = 2.0 * math.pi / self.config.period_s
        return tuple(c + a * math.sin(w * t + j) for j, (c, a) in
                     enumerate(zip(_CENTER, _AMPLITUDE, strict=True)))[:DOF]

    def frames(self, t: float) -> list[Frame]:
        q = self.position(t)
        return [*joint_command_frames(q[:6]), GripperCommand(q[6], self.config.gripper_effort)]
