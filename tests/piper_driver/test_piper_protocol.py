"""Byte-exact Piper frame codecs, checked against frames computed by hand from the protocol."""
from __future__ import annotations

import math

import pytest

from piper_driver.errors import FrameValueError, MalformedFrameError, UnknownFrameError
from piper_driver.protocol import (
    ALL_MOTORS,
    FRAME_TYPES,
    ArmStatus,
    CtrlMode,
    DriverHighSpeed,
    DriverLowSpeed,
    EmergencyStop,
    EndPoseRyRz,
    EndPoseXY,
    EndPoseZRx,
    GripperCommand,
    GripperFeedback,
    JointCommand,
    JointFeedback,
    Linkage,
    MasterSlaveConfig,
    MotionCtrl1,
    MotionCtrl2,
    MotorEnable,
    MoveMode,
    decode_frame,
    joint_command_frames,
    mdeg_to_rad,
    rad_to_mdeg,
)

H = bytes.fromhex

# (frame, can id, data): every value below was worked out by hand from the field tables.
ENCODED = [
    (JointCommand(0, math.radians(90.0), math.radians(-45.0)), 0x155, H("00015F90FFFF5038")),
    (JointCommand(2, 1.0, 0.0), 0x157, H("0000DFD000000000")),  # 1 rad = 57295.78 mdeg -> 57296
    (GripperCommand(0.05, 1.5, 0x01, 0x00), 0x159, H("0000C35005DC0100")),
    (GripperCommand(0.0, 0.0, 0x00, 0xAE), 0x159, H("000000000000" "00AE")),
    (MotionCtrl2(CtrlMode.CAN, MoveMode.J, 100), 0x151, H("0101640000000000")),
    (MotionCtrl1(emergency_stop=EmergencyStop.STOP), 0x150, H("0100000000000000")),
    (MotionCtrl1(emergency_stop=EmergencyStop.RESUME), 0x150, H("0200000000000000")),
    (MasterSlaveConfig(Linkage.FOLLOWER), 0x470, H("FC00000000000000")),
    (MasterSlaveConfig(Linkage.LEADER, 0x10, 0x20, 0x10), 0x470, H("FA10201000000000")),
    (MotorEnable(ALL_MOTORS, True), 0x471, H("0702000000000000")),
    (MotorEnable(3, False), 0x471, H("0301000000000000")),
    (JointFeedback(1, 0.0, math.radians(-45.5)), 0x2A6, H("00000000FFFF4E44")),
    (GripperFeedback(0.02, -0.2, 0xC0), 0x2A8, H("00004E20FF38C000")),
    (ArmStatus(0x01, 0x00, 0x01, 0x00, 0x01, 0x00, 0x003F), 0x2A1, H("010001000100003F")),
    (EndPoseXY(0.056128, -0.001), 0x2A2, H("0000DB40FFFFFC18")),
    (EndPoseZRx(0.213266, math.radians(180.0)), 0x2A3, H("0003411200" "02BF20")),
    (EndPoseRyRz(math.radians(85.0), math.radians(-0.001)), 0x2A4, H("00014C08FFFFFFFF")),
    (DriverHighSpeed(2, 1.234, -0.5, 123456), 0x252, H("04D2FE0C0001E240")),
    (DriverLowSpeed(6, 24.5, -5, 40, 0x40, 1.25), 0x266, H("00F5FFFB284004E2")),
]


@pytest.mark.parametrize(("frame", "can_id", "data"), ENCODED,
                         ids=[f"{type(f).__name__}-{i}" for i, (f, _, _) in enumerate(ENCODED)])
def test_encode_is_byte_exact(frame, can_id: int, data: bytes) -> None:
    assert frame.can_id == can_id
    assert frame.encode() == data


@pytest.mark.parametrize(("frame", "can_id", "data"), ENCODED,
                         ids=[f"{type(f).__name__}-{i}" for i, (f, _, _) in enumerate(ENCODED)])
def test_decode_gives_back_the_frame(frame, can_id: int, data: bytes) -> None:
    decoded = decode_frame(can_id, data)
    assert type(decoded) is type(frame)
    assert decoded.encode() == data
    for name in frame.__dataclass_fields__:  # equal up to the wire resolution (0.0005 deg)
        assert getattr(decoded, name) == pytest.approx(getattr(frame, name), abs=9e-6)


def test_every_frame_type_has_a_byte_exact_case() -> None:
    assert {type(f) for f, _, _ in ENCODED} == set(FRAME_TYPES)


def test_degree_conversion_is_exact_not_the_vendor_factor() -> None:
    assert rad_to_mdeg(math.pi / 2) == 90_000
    assert rad_to_mdeg(-math.pi) == -180_000
    assert rad_to_mdeg(1.0) == 57_296  # 1 / 0.017444 rad/deg would give 57_326
    assert mdeg_to_rad(90_000) == math.pi / 2
    # the wire resolution is 0.001 deg: a round trip is within half of it
    for q in (-2.618, -0.123456, 0.0, 0.5, 3.14):
        assert abs(mdeg_to_rad(rad_to_mdeg(q)) - q) <= math.radians(0.0005)


def test_joint_command_frames_split_six_joints_into_three_pairs() -> None:
    frames = joint_command_frames([0.1, 0.2, -0.3, 0.4, -0.5, 0.6])
    assert [f.can_id for f in frames] == [0x155, 0x156, 0x157]
    assert [f.joints for f in frames] == [(1, 2), (3, 4), (5, 6)]
    assert frames[1].first == -0.3 and frames[2].second == 0.6


def test_high_speed_effort_uses_the_per_motor_torque_constant() -> None:
    assert DriverHighSpeed(1, 0.0, 2.0, 0).effort == pytest.approx(2.0 * 1.18125)
    assert DriverHighSpeed(5, 0.0, 2.0, 0).effort == pytest.approx(2.0 * 0.95844)


def test_unknown_id_raises_unknown_frame_error() -> None:
    with pytest.raises(UnknownFrameError, match="unknown CAN id 0x7F0"):
        decode_frame(0x7F0, bytes(8))


@pytest.mark.parametrize(("can_id", "data", "match"), [
    (0x2A5, b"\x00\x01\x02", "expected 8 data bytes, got 3"),
    (0x2A1, bytes(9), "expected 8 data bytes, got 9"),
    (0x471, H("0705000000000000"), "enable flag must be one of 0x01, 0x02, got 5"),
    (0x471, H("0902000000000000"), "motor must be one of"),
    (0x151, H("0201640000000000"), "ctrl_mode must be one of"),
    (0x151, H("0101C80000000000"), "speed_percent must be one of 0..100, got 200"),
    (0x159, H("0000000017700100"), r"gripper effort must be in 0..5 N\*m, got 6.0"),
    (0x470, H("AA00000000000000"), "linkage must be one of"),
])
def test_malformed_frames_name_id_and_reason(can_id: int, data: bytes, match: str) -> None:
    with pytest.raises(MalformedFrameError, match=match) as info:
        decode_frame(can_id, data)
    assert info.value.can_id == can_id
    assert str(info.value).startswith(f"malformed frame 0x{can_id:03X}: ")


@pytest.mark.parametrize(("frame", "match"), [
    (JointCommand(0, math.nan, 0.0), "first must be finite, got nan"),
    (JointCommand(0, 0.0, math.inf), "second must be finite, got inf"),
    (JointCommand(0, 1e9, 0.0), "out of range for the wire format"),
    (GripperCommand(math.nan), "position must be finite"),
])
def test_encoding_refuses_values_the_wire_cannot_carry(frame, match: str) -> None:
    with pytest.raises(FrameValueError, match=match):
        frame.encode()


def test_constructing_an_out_of_domain_frame_fails() -> None:
    with pytest.raises(FrameValueError, match="pair must be one of 0..2, got 3"):
        JointCommand(3, 0.0, 0.0)
    with pytest.raises(FrameValueError, match="gripper effort"):
        GripperCommand(0.01, effort=math.nan)
    with pytest.raises(FrameValueError, match="expected 6 joint angles, got 5"):
        joint_command_frames([0.0] * 5)
