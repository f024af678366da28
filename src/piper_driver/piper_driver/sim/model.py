"""The simulated arm's physics and controller state, driven by decoded control frames.

Joints and gripper track their targets under velocity and acceleration limits (a trapezoidal
profile that brakes in time, so it never overshoots). Targets are accepted the way the arm does:
joint targets only in CAN control + MOVE J mode with the motors enabled (or from a leader while
this arm is a follower); out-of-limit targets are refused with ``TARGET_EXCEEDS_LIMIT``. An
emergency stop freezes everything until it is resumed.
"""
from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field

from piper_driver.limits import DOF, JOINT_NAMES, PIPER_LOWER, PIPER_UPPER
from piper_driver.protocol import (
    ALL_MOTORS,
    ALL_MOTORS_ALT,
    ArmStatusCode,
    CtrlMode,
    EmergencyStop,
    Frame,
    GripperCommand,
    JointCommand,
    Linkage,
    MasterSlaveConfig,
    MotionCtrl1,
    MotionCtrl2,
    MotorEnable,
    MoveMode,
)

_GRIPPER = DOF - 1
_AT_TARGET = 1e-6


@dataclass(frozen=True)
class ModelConfig:
    max_velocity: tuple[float, ...] = (3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 0.1)  # at 100 % speed
    max_acceleration: tuple[float, ...] = (15.0, 15.0, 15.0, 20.0, 20.0, 20.0, 1.0)
    initial: tuple[float, ...] = (0.0,) * DOF
    enabled: bool = False
    follower: bool = False  # obey leader frames (master-slave teleop)

    def __post_init__(self) -> None:
        for name in ("max_velocity", "max_acceleration", "initial"):
            if len(getattr(self, name)) != DOF:
                raise ValueError(f"{name} needs {DOF} values")
        for name, q, lo, hi in zip(JOINT_NAMES, self.initial, PIPER_LOWER, PIPER_UPPER,
                                   strict=True):
            if not lo <= q <= hi:
                raise ValueError(f"initial {name} position {q} is outside [{lo}, {hi}]")


@dataclass
class ArmModel:
    config: ModelConfig = field(default_factory=ModelConfig)

    def __post_init__(self) -> None:
        c = self.config
        self.positions = list(c.initial)
        self.velocities = [0.0] * DOF
        self.targets = list(c.initial)
        self.enabled = [c.enabled] * DOF
        self.ctrl_mode = CtrlMode.CAN if c.enabled else CtrlMode.STANDBY
        self.move_mode = MoveMode.J
        self.speed_percent = 100 if c.enabled else 50
        self.linkage = Linkage.FOLLOWER if c.follower else Linkage.NONE
        self.estopped = False
        self.limit_errors = 0  # bit i: joint i+1's last target was out of limits
        self.counters: Counter[str] = Counter()
        self._apply: dict[type[Frame], Callable[..., None]] = {
            MotorEnable: self._motor_enable,
            MotionCtrl1: self._motion_ctrl_1,
            MotionCtrl2: self._motion_ctrl_2,
            JointCommand: self._joint_command,
            GripperCommand: self._gripper_command,
            MasterSlaveConfig: self._master_slave,
        }

    # --- commands --------------------------------------------------------------------------------

    def apply(self, frame: Frame, from_leader: bool = False) -> None:
        """Act on one control frame; feedback frames and the rest are ignored (counted)."""
        handler = self._apply.get(type(frame))
        if handler is None:
            self.counters["ignored_frames"] += 1
            return
        handler(frame, from_leader)

    @property
    def arm_state(self) -> ArmStatusCode:
        if self.estopped:
            return ArmStatusCode.EMERGENCY_STOP
        return ArmStatusCode.TARGET_EXCEEDS_LIMIT if self.limit_errors else ArmStatusCode.NORMAL

    @property
    def at_target(self) -> bool:
        return all(abs(t - p) < _AT_TARGET for t, p in zip(self.targets, self.positions,
                                                           strict=True))

    def _motor_enable(self, frame: MotorEnable, from_leader: bool) -> None:
        motors = range(DOF) if frame.motor in (ALL_MOTORS, ALL_MOTORS_ALT) else (frame.motor - 1,)
        for m in motors:
            self.enabled[m] = frame.enable
            self.targets[m] = self.positions[m]  # a motor (re)enabled holds where it is
            self.velocities[m] = 0.0
        self.counters["enable" if frame.enable else "disable"] += 1

    def _motion_ctrl_1(self, frame: MotionCtrl1, from_leader: bool) -> None:
        if frame.emergency_stop == EmergencyStop.STOP:
            self.estopped = True
            self.velocities = [0.0] * DOF
            self.targets = list(self.positions)
            self.counters["estop"] += 1
        elif frame.emergency_stop == EmergencyStop.RESUME:
            self.estopped = False
            self.targets = list(self.positions)
            self.counters["resume"] += 1

    def _motion_ctrl_2(self, frame: MotionCtrl2, from_leader: bool) -> None:
        self.ctrl_mode = CtrlMode(frame.ctrl_mode)
        self.move_mode = MoveMode(frame.move_mode)
        self.speed_percent = frame.speed_percent

    def _accepts(self, from_leader: bool) -> bool:
        if self.estopped:
            return False
        if from_leader:
            return self.linkage == Linkage.FOLLOWER
        return self.ctrl_mode == CtrlMode.CAN and self.move_mode == MoveMode.J

    def _set_target(self, joint: int, value: float) -> None:
        if not self.enabled[joint]:
            self.counters["ignored_disabled"] += 1
            return
        bit = 1 << joint if joint < _GRIPPER else 0
        if PIPER_LOWER[joint] <= value <= PIPER_UPPER[joint]:
            self.targets[joint] = value
            self.limit_errors &= ~bit
        else:
            self.limit_errors |= bit
            self.counters["rejected_out_of_limit"] += 1

    def _joint_command(self, frame: JointCommand, from_leader: bool) -> None:
        if not self._accepts(from_leader):
            self.counters["ignored_mode"] += 1
            return
        first, second = frame.joints
        self._set_target(first - 1, frame.first)
        self._set_target(second - 1, frame.second)
        self.counters["joint_targets"] += 1

    def _gripper_command(self, frame: GripperCommand, from_leader: bool) -> None:
        if frame.code in (0x00, 0x02):
            self.enabled[_GRIPPER] = False
            return
        if not self._accepts(from_leader):
            self.counters["ignored_mode"] += 1
            return
        self.enabled[_GRIPPER] = True
        self._set_target(_GRIPPER, frame.position)

    def _master_slave(self, frame: MasterSlaveConfig, from_leader: bool) -> None:
        self.linkage = Linkage(frame.linkage)

    # --- physics ---------------------------------------------------------------------------------

    def advance(self, dt: float) -> None:
        """Move every enabled joint toward its target for ``dt`` seconds."""
        if self.estopped:
            return
        scale = self.speed_percent / 100.0
        c = self.config
        for j in range(DOF):
            if not self.enabled[j]:
                self.velocities[j] = 0.0
                continue
            self.positions[j], self.velocities[j] = track_target(
                self.positions[j], self.velocities[j], self.targets[j],
                c.max_velocity[j] * scale, c.max_acceleration[j], dt)


def track_target(q: float, v: float, target: float, vmax: float, amax: float,
                 dt: float) -> tuple[float, float]:
    """One ``dt`` step of the trapezoidal profile from (q, v) toward ``target``."""
    error = target - q
    if abs(error) < _AT_TARGET and abs(v) < amax * dt:
        return target, 0.0
    # Fastest speed that still stops on the target in whole ticks of decelerating by amax*dt.
    half = amax * dt / 2.0
    stoppable = math.sqrt(half * half + 2.0 * amax * abs(error)) - half
    braking = math.copysign(min(vmax, stoppable), error)
    v += min(max(braking - v, -amax * dt), amax * dt)
    step = v * dt
    if (error > 0 and step >= error) or (error < 0 and step <= error):
        return target, 0.0
    return q + step, v
