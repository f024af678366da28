"""Command validation: names, partial commands, non-finite values, time order."""
from __future__ import annotations

import math

import pytest

from piper_driver.commands import chunk_from_trajectory, setpoint_from_joint_state
from piper_driver.errors import CommandRejected
from piper_driver.limits import JOINT_NAMES

REF = (0.1, 0.5, -0.5, 0.2, 0.0, 0.3, 0.02)


def test_partial_joint_command_keeps_the_other_joints_at_the_reference() -> None:
    target = setpoint_from_joint_state(["gripper", "joint3"], [0.05, -1.0], REF)
    assert target == (0.1, 0.5, -1.0, 0.2, 0.0, 0.3, 0.05)


def test_chunk_times_are_stamp_plus_time_from_start_and_zero_stamp_means_now() -> None:
    points = [[0.0] * 7, [0.1] * 7]
    chunk = chunk_from_trajectory(JOINT_NAMES, [0.0, 0.04], points, 50.0, 60.0, None, 3)
    assert chunk.times == (50.0, 50.04) and chunk.generation == 3
    chunk = chunk_from_trajectory(JOINT_NAMES, [0.0, 0.04], points, 0.0, 60.0, None, 3)
    assert chunk.times == (60.0, 60.04)


@pytest.mark.parametrize(("names", "positions", "reference", "reason", "match"), [
    (["joint1", "elbow"], [0.0, 0.0], REF, "bad_joint_names",
     r"unknown joint name\(s\) \['elbow'\]"),
    (["joint1", "joint1"], [0.0, 0.0], REF, "bad_joint_names", "duplicate joint names"),
    ([], [], REF, "empty", "no joint names"),
    (["joint1"], [0.0, 1.0], REF, "length_mismatch", "2 positions for 1 joint names"),
    (["joint1", "joint2"], [math.nan, 0.0], REF, "not_finite", "contains nan"),
    (["joint1"], [math.inf], REF, "not_finite", "contains inf"),
    (["joint1"], [0.1], None, "no_reference", "needs joint feedback"),
])
def test_bad_joint_commands_are_rejected_with_a_reason(names, positions, reference, reason,
                                                       match) -> None:
    with pytest.raises(CommandRejected, match=match) as info:
        setpoint_from_joint_state(names, positions, reference)
    assert info.value.reason == reason
    assert str(info.value).startswith(f"{reason}: ")


@pytest.mark.parametrize(("offsets", "points", "reason"), [
    ([0.0, 0.0], [[0.0] * 7, [0.0] * 7], "time_order"),
    ([0.04, 0.0], [[0.0] * 7, [0.0] * 7], "time_order"),
    ([-0.04, 0.0], [[0.0] * 7, [0.0] * 7], "time_order"),
    ([0.0, math.nan], [[0.0] * 7, [0.0] * 7], "time_order"),
    ([0.0], [[0.0] * 7, [0.0] * 7], "length_mismatch"),
    ([], [], "empty"),
    ([0.0, 0.04], [[0.0] * 7, [0.0] * 6 + [math.nan]], "not_finite"),
])
def test_bad_chunks_are_rejected_with_a_reason(offsets, points, reason) -> None:
    with pytest.raises(CommandRejected) as info:
        chunk_from_trajectory(JOINT_NAMES, offsets, points, 1.0, 1.0, REF, 1)
    assert info.value.reason == reason
