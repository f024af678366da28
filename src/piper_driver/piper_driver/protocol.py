"""AgileX Piper CAN frames: typed, big-endian codecs with exact SI unit conversion.

Every frame is a frozen dataclass holding SI values (rad, m, N*m, A, V, degC); ``encode()`` gives
its 8 data bytes and ``decode_frame(can_id, data)`` picks the class by id. Decoding raises only
``UnknownFrameError`` or ``MalformedFrameError``, so a receive loop can count a bad frame and go
on. Angles travel as int32 0.001 deg and are converted with ``math.radians``/``math.degrees``
(the vendor's ROS node multiplies by 0.017444, 0.05 % off); lengths as int32 0.001 mm.
"""
from __future__ import annotations

import math
import struct
from collections.abc import Callable
from dataclasses import astuple, dataclass
from enum import IntEnum, IntFlag
from typing import ClassVar, Self

from piper_driver.errors import FrameValueError, MalformedFrameError, UnknownFrameError

FRAME_BYTES = 8
ALL_MOTORS = 7  # motor number the vendor tools use for "every joint and the gripper"
ALL_MOTORS_ALT = 0xFF  # the same, as the protocol table spells it


# --- units -------------------------------------------------------------------------------------

def rad_to_mdeg(rad: float) -> int:
    """Radians -> the wire's integer 0.001 degree (rounded to nearest)."""
    return round(math.degrees(rad) * 1000.0)


def mdeg_to_rad(mdeg: int) -> float:
    return math.radians(mdeg / 1000.0)


def m_to_um(metres: float) -> int:
    """Metres -> the wire's integer 0.001 mm."""
    return round(metres * 1_000_000.0)


def um_to_m(um: int) -> float:
    return um / 1_000_000.0


def milli(value: float) -> int:
    """SI value -> integer thousandths (N*m, A, rad/s on the wire)."""
    return round(value * 1000.0)


# --- enumerations the driver and the simulator act on --------------------------------------------

class CtrlMode(IntEnum):
    STANDBY = 0x00
    CAN = 0x01
    TEACHING = 0x02
    ETHERNET = 0x03
    WIFI = 0x04
    REMOTE = 0x05
    LINKAGE_TEACHING = 0x06
    OFFLINE_TRAJECTORY = 0x07


class MoveMode(IntEnum):
    P = 0x00
    J = 0x01
    L = 0x02
    C = 0x03
    M = 0x04
    CPV = 0x05


class ArmStatusCode(IntEnum):
    """Byte 1 of 0x2A1."""

    NORMAL = 0x00
    EMERGENCY_STOP = 0x01
    NO_SOLUTION = 0x02
    SINGULARITY = 0x03
    TARGET_EXCEEDS_LIMIT = 0x04
    JOINT_COMMUNICATION_ERROR = 0x05
    BRAKE_NOT_RELEASED = 0x06
    COLLISION = 0x07
    TEACH_OVERSPEED = 0x08
    JOINT_STATUS_ERROR = 0x09
    OTHER_ERROR = 0x0A


class EmergencyStop(IntEnum):
    NONE = 0x00
    STOP = 0x01
    RESUME = 0x02


class Linkage(IntEnum):
    """Byte 0 of 0x470: master/slave (leader/follower) role."""

    NONE = 0x00
    LEADER = 0xFA  # "teaching input arm": emits joint control frames
    FOLLOWER = 0xFC  # "motion output arm": obeys them


class DriverStatus(IntFlag):
    """Status byte of 0x261-0x266 (and, with bits 4 and 7 meaning sensor/zeroed, of 0x2A8)."""

    VOLTAGE_LOW = 0x01
    MOTOR_OVERHEAT = 0x02
    OVERCURRENT = 0x04
    DRIVER_OVERHEAT = 0x08
    COLLISION = 0x10
    DRIVER_ERROR = 0x20
    ENABLED = 0x40
    STALL = 0x80


GRIPPER_ENABLE = 0x01
GRIPPER_SET_ZERO = 0xAE
GRIPPER_MAX_EFFORT_NM = 5.0

# Torque per ampere of motor current (0x251-0x256): the big motors 1-3 and the small ones 4-6.
EFFORT_PER_AMP = (1.18125, 1.18125, 1.18125, 0.95844, 0.95844, 0.95844)


# --- frame base ----------------------------------------------------------------------------------

def _check(name: str, value: int, allowed: range | tuple[int, ...]) -> None:
    if value not in allowed:
        shown = f"{allowed.start}..{allowed.stop - 1}" if isinstance(allowed, range) else (
            ", ".join(f"0x{v:02X}" for v in allowed))
        raise FrameValueError(f"{name} must be one of {shown}, got {value!r}")


def _pack(layout: struct.Struct, *values: int) -> bytes:
    try:
        return layout.pack(*values)
    except struct.error as e:
        raise FrameValueError(f"value out of range for the wire format: {e}") from e


def _convert(fn: Callable[[float], int], value: float, name: str) -> int:
    if not math.isfinite(value):
        raise FrameValueError(f"{name} must be finite, got {value!r}")
    try:
        return fn(value)
    except OverflowError:  # finite, but infinite once scaled to wire units
        raise FrameValueError(f"{name} {value!r} is out of range for the wire format") from None


class Frame:
    """A typed Piper frame. Subclasses set ``IDS`` and implement the wire mapping."""

    __slots__ = ()
    IDS: ClassVar[tuple[int, ...]]
    LAYOUT: ClassVar[struct.Struct]

    @property
    def can_id(self) -> int:
        return self.IDS[0]

    def encode(self) -> bytes:
        return _pack(self.LAYOUT, *self._wire())

    def _wire(self) -> tuple[int, ...]:
        return astuple(self)  # type: ignore[call-overload]

    @classmethod
    def decode(cls, can_id: int, data: bytes) -> Self:
        if len(data) != FRAME_BYTES:
            raise MalformedFrameError(can_id, f"expected {FRAME_BYTES} data bytes, got {len(data)}")
        try:
            return cls._from_wire(can_id, cls.LAYOUT.unpack(data))
        except FrameValueError as e:
            raise MalformedFrameError(can_id, str(e)) from e

    @classmethod
    def _from_wire(cls, can_id: int, values: tuple[int, ...]) -> Self:
        return cls(*values)


class _Indexed(Frame):
    """A frame family sent on consecutive ids (one per joint, joint pair or pose part)."""

    __slots__ = ()
    COUNT: ClassVar[int]

    @property
    def index(self) -> int:
        raise NotImplementedError

    @property
    def can_id(self) -> int:
        return self.IDS[0] + self.index


def _ids(first: int, count: int) -> tuple[int, ...]:
    return tuple(range(first, first + count))


# --- feedback -----------------------------------------------------------------------------------

@dataclass(frozen=True, slots=True)
class ArmStatus(Frame):
    """0x2A1: control mode, arm state, move mode, teach and motion status, error bits."""

    IDS = (0x2A1,)
    LAYOUT = struct.Struct(">BBBBBBH")

    ctrl_mode: int
    arm_state: int
    move_mode: int
    teach_status: int
    motion_status: int  # 0 reached target, 1 moving
    trajectory_index: int
    error_code: int  # bits 0-5: joint 1-6 angle limit exceeded


@dataclass(frozen=True, slots=True)
class EndPoseXY(Frame):
    """0x2A2: end-effector x, y (m)."""

    IDS = (0x2A2,)
    LAYOUT = struct.Struct(">ii")
    x: float
    y: float

    def _wire(self) -> tuple[int, ...]:
        return _convert(m_to_um, self.x, "x"), _convert(m_to_um, self.y, "y")

    @classmethod
    def _from_wire(cls, can_id: int, values: tuple[int, ...]) -> Self:
        return cls(um_to_m(values[0]), um_to_m(values[1]))


@dataclass(frozen=True, slots=True)
class EndPoseZRx(Frame):
    """0x2A3: end-effector z (m) and roll rx (rad)."""

    IDS = (0x2A3,)
    LAYOUT = struct.Struct(">ii")
    z: float
    rx: float

    def _wire(self) -> tuple[int, ...]:
        return _convert(m_to_um, self.z, "z"), _convert(rad_to_mdeg, self.rx, "rx")

    @classmethod
    def _from_wire(cls, can_id: int, values: tuple[int, ...]) -> Self:
        return cls(um_to_m(values[0]), mdeg_to_rad(values[1]))


@dataclass(frozen=True, slots=True)
class EndPoseRyRz(Frame):
    """0x2A4: end-effector pitch ry and yaw rz (rad)."""

    IDS = (0x2A4,)
    LAYOUT = struct.Struct(">ii")
    ry: float
    rz: float

    def _wire(self) -> tuple[int, ...]:
        return _convert(rad_to_mdeg, self.ry, "ry"), _convert(rad_to_mdeg, self.rz, "rz")

    @classmethod
    def _from_wire(cls, can_id: int, values: tuple[int, ...]) -> Self:
        return cls(mdeg_to_rad(values[0]), mdeg_to_rad(values[1]))


@dataclass(frozen=True, slots=True)
class _JointPair(_Indexed):
    """Two joint angles (rad); ``pair`` 0, 1, 2 carries joints 1-2, 3-4, 5-6."""

    LAYOUT = struct.Struct(">ii")
    COUNT = 3
    pair: int
    first: float
    second: float

    def __post_init__(self) -> None:
        _check("pair", self.pair, range(self.COUNT))

    @property
    def index(self) -> int:
        return self.pair

    @property
    def joints(self) -> tuple[int, int]:
        """The 1-based joint numbers this frame carries."""
        return 2 * self.pair + 1, 2 * self.pair + 2

    def _wire(self) -> tuple[int, ...]:
        return (_convert(rad_to_mdeg, self.first, "first"),
                _convert(rad_to_mdeg, self.second, "second"))

    @classmethod
    def _from_wire(cls, can_id: int, values: tuple[int, ...]) -> Self:
        return cls(can_id - cls.IDS[0], mdeg_to_rad(values[0]), mdeg_to_rad(values[1]))


class JointFeedback(_JointPair):
    """0x2A5-0x2A7: measured joint angles."""

    __slots__ = ()
    IDS = _ids(0x2A5, 3)


class JointCommand(_JointPair):
    """0x155-0x157: joint targets (sent by the driver, or by a leader arm in teleop)."""

    __slots__ = ()
    IDS = _ids(0x155, 3)


def joint_command_frames(angles: tuple[float, ...] | list[float]) -> tuple[JointCommand, ...]:
    """Six joint targets (rad) -> the three 0x155-0x157 frames."""
    if len(angles) != 6:
        raise FrameValueError(f"expected 6 joint angles, got {len(angles)}")
    return tuple(JointCommand(p, angles[2 * p], angles[2 * p + 1]) for p in range(3))


@dataclass(frozen=True, slots=True)
class GripperFeedback(Frame):
    """0x2A8: gripper stroke (m), effort (N*m) and status bits."""

    IDS = (0x2A8,)
    LAYOUT = struct.Struct(">ihBx")
    position: float
    effort: float
    status: int

    def _wire(self) -> tuple[int, ...]:
        return (_convert(m_to_um, self.position, "position"),
                _convert(milli, self.effort, "effort"), self.status)

    @classmethod
    def _from_wire(cls, can_id: int, values: tuple[int, ...]) -> Self:
        return cls(um_to_m(values[0]), values[1] / 1000.0, values[2])


@dataclass(frozen=True, slots=True)
class _DriverInfo(_Indexed):
    """Base of the per-motor driver frames; ``motor`` is 1..6."""

    COUNT = 6

    def __post_init__(self) -> None:
        _check("motor", self.motor, range(1, self.COUNT + 1))  # type: ignore[attr-defined]

    @property
    def index(self) -> int:
        return self.motor - 1  # type: ignore[attr-defined]


@dataclass(frozen=True, slots=True)
class DriverHighSpeed(_DriverInfo):
    """0x251-0x256: motor speed (rad/s), current (A) and raw encoder position."""

    IDS = _ids(0x251, 6)
    LAYOUT = struct.Struct(">hhi")
    motor: int
    speed: float
    current: float
    position_raw: int

    @property
    def effort(self) -> float:
        """Joint torque (N*m) from motor current, with the vendor's per-motor constant."""
        return self.current * EFFORT_PER_AMP[self.motor - 1]

    def _wire(self) -> tuple[int, ...]:
        return (_convert(milli, self.speed, "speed"), _convert(milli, self.current, "current"),
                self.position_raw)

    @classmethod
    def _from_wire(cls, can_id: int, values: tuple[int, ...]) -> Self:
        return cls(can_id - cls.IDS[0] + 1, values[0] / 1000.0, values[1] / 1000.0, values[2])


@dataclass(frozen=True, slots=True)
class DriverLowSpeed(_DriverInfo):
    """0x261-0x266: bus voltage (V), driver/motor temperature (degC), status, bus current (A)."""

    IDS = _ids(0x261, 6)
    LAYOUT = struct.Struct(">HhbBH")
    motor: int
    voltage: float
    driver_temp: int
    motor_temp: int
    status: int
    bus_current: float

    @property
    def enabled(self) -> bool:
        return bool(self.status & DriverStatus.ENABLED)

    def _wire(self) -> tuple[int, ...]:
        return (_convert(lambda v: round(v * 10.0), self.voltage, "voltage"), self.driver_temp,
                self.motor_temp, self.status, _convert(milli, self.bus_current, "bus_current"))

    @classmethod
    def _from_wire(cls, can_id: int, values: tuple[int, ...]) -> Self:
        return cls(can_id - cls.IDS[0] + 1, values[0] / 10.0, values[1], values[2], values[3],
                   values[4] / 1000.0)


# --- control ------------------------------------------------------------------------------------

@dataclass(frozen=True, slots=True)
class MotionCtrl1(Frame):
    """0x150: emergency stop / resume, trajectory and drag-teach control."""

    IDS = (0x150,)
    LAYOUT = struct.Struct(">BBBBHH")
    emergency_stop: int = EmergencyStop.NONE
    track_ctrl: int = 0
    drag_teach_ctrl: int = 0
    trajectory_index: int = 0
    name_index: int = 0
    crc16: int = 0

    def __post_init__(self) -> None:
        _check("emergency_stop", self.emergency_stop, range(3))
        _check("track_ctrl", self.track_ctrl, range(9))
        _check("drag_teach_ctrl", self.drag_teach_ctrl, range(8))


@dataclass(frozen=True, slots=True)
class MotionCtrl2(Frame):
    """0x151: control mode, move mode, speed percentage (what joint targets mean and how fast)."""

    IDS = (0x151,)
    LAYOUT = struct.Struct(">BBBBBB2x")
    ctrl_mode: int = CtrlMode.CAN
    move_mode: int = MoveMode.J
    speed_percent: int = 50
    mit_mode: int = 0x00
    residence_time: int = 0
    installation_pos: int = 0

    def __post_init__(self) -> None:
        _check("ctrl_mode", self.ctrl_mode, (0x00, 0x01, 0x03, 0x04, 0x07))
        _check("move_mode", self.move_mode, range(6))
        _check("speed_percent", self.speed_percent, range(101))
        _check("mit_mode", self.mit_mode, (0x00, 0xAD, 0xFF))
        _check("installation_pos", self.installation_pos, range(4))


@dataclass(frozen=True, slots=True)
class GripperCommand(Frame):
    """0x159: gripper stroke target (m), effort limit (N*m, 0..5), enable code, set-zero flag."""

    IDS = (0x159,)
    LAYOUT = struct.Struct(">iHBB")
    position: float
    effort: float = 1.0
    code: int = GRIPPER_ENABLE  # 0 disable, 1 enable, 2 disable + clear error, 3 enable + clear
    set_zero: int = 0

    def __post_init__(self) -> None:
        if not 0.0 <= self.effort <= GRIPPER_MAX_EFFORT_NM:
            raise FrameValueError(f"gripper effort must be in 0..5 N*m, got {self.effort!r}")
        _check("code", self.code, range(4))
        _check("set_zero", self.set_zero, (0x00, GRIPPER_SET_ZERO))

    def _wire(self) -> tuple[int, ...]:
        return (_convert(m_to_um, self.position, "position"), milli(self.effort), self.code,
                self.set_zero)

    @classmethod
    def _from_wire(cls, can_id: int, values: tuple[int, ...]) -> Self:
        return cls(um_to_m(values[0]), values[1] / 1000.0, values[2], values[3])


@dataclass(frozen=True, slots=True)
class MasterSlaveConfig(Frame):
    """0x470: make this arm a teleop leader or follower, with optional id offsets."""

    IDS = (0x470,)
    LAYOUT = struct.Struct(">BBBB4x")
    linkage: int = Linkage.NONE
    feedback_offset: int = 0
    ctrl_offset: int = 0
    linkage_offset: int = 0

    def __post_init__(self) -> None:
        _check("linkage", self.linkage, tuple(Linkage))
        for name in ("feedback_offset", "ctrl_offset", "linkage_offset"):
            _check(name, getattr(self, name), (0x00, 0x10, 0x20))


@dataclass(frozen=True, slots=True)
class MotorEnable(Frame):
    """0x471: enable or disable one motor (1-6 joints) or all of them (7 / 0xFF)."""

    IDS = (0x471,)
    LAYOUT = struct.Struct(">BB6x")
    motor: int
    enable: bool

    def __post_init__(self) -> None:
        _check("motor", self.motor, (1, 2, 3, 4, 5, 6, ALL_MOTORS, ALL_MOTORS_ALT))

    def _wire(self) -> tuple[int, ...]:
        return self.motor, 0x02 if self.enable else 0x01

    @classmethod
    def _from_wire(cls, can_id: int, values: tuple[int, ...]) -> Self:
        _check("enable flag", values[1], (0x01, 0x02))
        return cls(values[0], values[1] == 0x02)


FRAME_TYPES: tuple[type[Frame], ...] = (
    ArmStatus, EndPoseXY, EndPoseZRx, EndPoseRyRz, JointFeedback, GripperFeedback,
    DriverHighSpeed, DriverLowSpeed,
    MotionCtrl1, MotionCtrl2, JointCommand, GripperCommand, MasterSlaveConfig, MotorEnable,
)
_BY_ID: dict[int, type[Frame]] = {can_id: cls for cls in FRAME_TYPES for can_id in cls.IDS}


def frame_type(can_id: int) -> type[Frame] | None:
    return _BY_ID.get(can_id)


def decode_frame(can_id: int, data: bytes | bytearray) -> Frame:
    """Bytes from the bus -> typed frame; raises only Unknown/MalformedFrameError."""
    cls = _BY_ID.get(can_id)
    if cls is None:
        raise UnknownFrameError(can_id)
    return cls.decode(can_id, bytes(data))
