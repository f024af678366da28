"""Properties of the CAN frame codecs and the SLCAN line format, over generated inputs."""
from __future__ import annotations

import dataclasses
import math
import re
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from piper_driver.errors import FrameValueError, MalformedFrameError, UnknownFrameError
from piper_driver.protocol import (
    ALL_MOTORS,
    ALL_MOTORS_ALT,
    FRAME_TYPES,
    GRIPPER_SET_ZERO,
    ArmStatus,
    DriverHighSpeed,
    DriverLowSpeed,
    EndPoseRyRz,
    EndPoseXY,
    EndPoseZRx,
    Frame,
    GripperCommand,
    GripperFeedback,
    JointCommand,
    JointFeedback,
    Linkage,
    MasterSlaveConfig,
    MotionCtrl1,
    MotionCtrl2,
    MotorEnable,
    decode_frame,
    frame_type,
)
from piper_driver.sim.link import RawFrame
from piper_driver.sim.slcan import encode_frame, parse_frame

KNOWN_IDS = sorted({can_id for cls in FRAME_TYPES for can_id in cls.IDS})
ids = st.one_of(st.sampled_from(KNOWN_IDS), st.integers(0, 0x7FF))
payloads = st.one_of(st.binary(min_size=8, max_size=8), st.binary(max_size=8))


def padding(layout: struct.Struct) -> set[int]:
    """Offsets of the pad bytes ('x') of a big-endian layout: the encoder writes them as 0."""
    pads, offset = set(), 0
    for count, code in re.findall(r"(\d*)([a-zA-Z])", layout.format):
        size = int(count or 1) * struct.calcsize(f">{code}")
        if code == "x":
            pads.update(range(offset, offset + size))
        offset += size
    return pads


@given(can_id=ids, data=payloads)
def test_any_frame_decodes_or_is_refused_as_unknown_or_malformed(can_id: int,
                                                                 data: bytes) -> None:
    try:
        frame = decode_frame(can_id, data)
    except (UnknownFrameError, MalformedFrameError) as e:
        assert e.can_id == can_id
        assert isinstance(e, UnknownFrameError) == (frame_type(can_id) is None)
        return
    assert type(frame) is frame_type(can_id) and frame.can_id == can_id
    encoded = frame.encode()  # what the frame means, written back: the same bytes but padding
    pads = padding(frame.LAYOUT)
    assert encoded == bytes(0 if i in pads else b for i, b in enumerate(data))
    assert decode_frame(can_id, encoded) == frame


# SI values well inside what the wire carries, and the wire's resolution for each float field.
ANGLE = st.floats(-3000.0, 3000.0)  # rad; int32 millidegrees reach about 37480 rad
LENGTH = st.floats(-1000.0, 1000.0)  # m; int32 micrometres reach about 2147 m
MILLI16 = st.floats(-30.0, 30.0)  # int16 thousandths
RESOLUTION = {
    **dict.fromkeys(("first", "second", "rx", "ry", "rz"), math.radians(0.001)),
    **dict.fromkeys(("x", "y", "z", "position"), 1e-6),
    **dict.fromkeys(("speed", "current", "effort", "bus_current"), 1e-3),
    "voltage": 0.1,
}
byte, word = st.integers(0, 0xFF), st.integers(0, 0xFFFF)
FRAMES: dict[type[Frame], st.SearchStrategy[Frame]] = {
    ArmStatus: st.builds(ArmStatus, byte, byte, byte, byte, byte, byte, word),
    EndPoseXY: st.builds(EndPoseXY, LENGTH, LENGTH),
    EndPoseZRx: st.builds(EndPoseZRx, LENGTH, ANGLE),
    EndPoseRyRz: st.builds(EndPoseRyRz, ANGLE, ANGLE),
    JointFeedback: st.builds(JointFeedback, st.integers(0, 2), ANGLE, ANGLE),
    JointCommand: st.builds(JointCommand, st.integers(0, 2), ANGLE, ANGLE),
    GripperFeedback: st.builds(GripperFeedback, LENGTH, MILLI16, byte),
    GripperCommand: st.builds(GripperCommand, LENGTH, st.floats(0.0, 5.0), st.integers(0, 3),
                              st.sampled_from((0, GRIPPER_SET_ZERO))),
    DriverHighSpeed: st.builds(DriverHighSpeed, st.integers(1, 6), MILLI16, MILLI16,
                               st.integers(-(2**31), 2**31 - 1)),
    DriverLowSpeed: st.builds(DriverLowSpeed, st.integers(1, 6), st.floats(0.0, 6000.0),
                              st.integers(-(2**15), 2**15 - 1), st.integers(-128, 127), byte,
                              st.floats(0.0, 60.0)),
    MotionCtrl1: st.builds(MotionCtrl1, st.integers(0, 2), st.integers(0, 8), st.integers(0, 7),
                           byte, word, word),
    MotionCtrl2: st.builds(MotionCtrl2, st.sampled_from((0, 1, 3, 4, 7)), st.integers(0, 5),
                           st.integers(0, 100), st.sampled_from((0, 0xAD, 0xFF)), byte,
                           st.integers(0, 3)),
    MasterSlaveConfig: st.builds(MasterSlaveConfig, st.sampled_from(tuple(Linkage)),
                                 *[st.sampled_from((0, 0x10, 0x20))] * 3),
    MotorEnable: st.builds(MotorEnable, st.sampled_from((*range(1, 7), ALL_MOTORS,
                                                         ALL_MOTORS_ALT)), st.booleans()),
}


def test_every_frame_type_has_a_strategy() -> None:
    assert set(FRAMES) == set(FRAME_TYPES)


@pytest.mark.parametrize("cls", FRAME_TYPES, ids=lambda cls: cls.__name__)
@settings(max_examples=40)  # per frame type
@given(data=st.data())
def test_encode_then_decode_gives_the_values_back(cls: type[Frame], data: st.DataObject) -> None:
    frame = data.draw(FRAMES[cls])
    encoded = frame.encode()
    assert len(encoded) == 8
    decoded = decode_frame(frame.can_id, encoded)
    assert type(decoded) is cls
    for field in dataclasses.fields(frame):
        sent, got = getattr(frame, field.name), getattr(decoded, field.name)
        if field.name in RESOLUTION:  # rounded to the nearest step of the wire
            assert abs(got - sent) <= RESOLUTION[field.name] / 2 * (1 + 1e-9) + 1e-12 * abs(sent)
        else:
            assert got == sent
    assert decoded.encode() == encoded


@settings(max_examples=100)
@given(pair=st.integers(0, 2), first=st.floats(), second=st.floats())
def test_joint_targets_the_wire_cannot_carry_are_refused_as_frame_value_errors(
        pair: int, first: float, second: float) -> None:
    frame = JointCommand(pair, first, second)
    try:
        encoded = frame.encode()
    except FrameValueError as e:
        assert "first" in str(e) or "second" in str(e) or "wire format" in str(e)
        assert not all(math.isfinite(v) and abs(math.degrees(v)) < 2_147_483 for v in
                       (first, second))
        return
    assert len(encoded) == 8
    assert all(math.isfinite(v) and abs(math.degrees(v)) < 2_147_484 for v in (first, second))


@settings(max_examples=100)
@given(position=st.floats(), effort=st.floats())
def test_gripper_values_the_wire_cannot_carry_are_refused_as_frame_value_errors(
        position: float, effort: float) -> None:
    try:
        encoded = GripperFeedback(position, effort, 0).encode()
    except FrameValueError as e:
        assert "position" in str(e) or "effort" in str(e) or "wire format" in str(e)
        return
    assert decode_frame(0x2A8, encoded).effort == round(effort * 1000) / 1000


# --- SLCAN -------------------------------------------------------------------------------------

@st.composite
def raw_frames(draw: st.DrawFn) -> RawFrame:
    extended, remote = draw(st.booleans()), draw(st.booleans())
    can_id = draw(st.integers(0, (1 << (29 if extended else 11)) - 1))
    data = bytes(draw(st.integers(0, 8))) if remote else draw(st.binary(max_size=8))
    return RawFrame(can_id, data, extended, remote)


@given(frame=raw_frames())
def test_slcan_lines_parse_back_to_the_frame(frame: RawFrame) -> None:
    line = encode_frame(frame)
    assert line.endswith(b"\r") and b"\r" not in line[:-1]
    assert parse_frame(line[:-1]) == frame


@settings(max_examples=100)
@given(frame=raw_frames(), stamp=st.integers(0, 2**32))
def test_a_timestamp_is_four_hex_digits_after_the_frame(frame: RawFrame, stamp: int) -> None:
    line = encode_frame(frame, timestamp_ms=stamp)
    assert parse_frame(line[:-5]) == frame
    assert re.fullmatch(rb"[0-9A-F]{4}", line[-5:-1]) and int(line[-5:-1], 16) == stamp % 60000


# Characters int() and bytes.fromhex() would take in places where Lawicel allows none.
TRICKY = st.sampled_from([b"-", b"+", b"_", b" ", b"\t", b"\n", b"\x0b", b"0x", b"\xd9\xa3",
                          b"9", b"G", b"f", b""])


@st.composite
def damaged_lines(draw: st.DrawFn) -> bytes:
    """A frame line with a few bytes replaced, inserted or removed."""
    line = encode_frame(draw(raw_frames()))[:-1]
    for _ in range(draw(st.integers(1, 3))):
        at = draw(st.integers(0, len(line)))
        cut = draw(st.integers(0, 2))
        line = line[:at] + draw(TRICKY) + line[at + cut:]
    return line


@given(line=st.one_of(damaged_lines(), st.binary(max_size=30)))
def test_any_line_is_a_canonical_frame_or_a_frame_value_error(line: bytes) -> None:
    try:
        frame = parse_frame(line)
    except FrameValueError:
        return
    # Accepted only if it is exactly how the frame is written (hex digits in either case).
    assert encode_frame(frame)[:-1] == line[:1] + line[1:].upper()
