"""One consistent joint state per feedback cycle; leader frames as teleop labels."""
from __future__ import annotations

import math

import pytest

from piper_driver.assembly import CycleAssembler
from piper_driver.feedback import FeedbackTracker
from piper_driver.protocol import (
    DriverHighSpeed,
    DriverLowSpeed,
    GripperCommand,
    GripperFeedback,
    JointCommand,
    JointFeedback,
)
from piper_driver.teleop import LeaderObserver


def cycle(q: float) -> list:
    return [JointFeedback(0, q, q + 0.1), JointFeedback(1, -q, q + 0.3),
            JointFeedback(2, q + 0.4, q + 0.5), GripperFeedback(0.01 * q, 0.5, 0x40)]


def test_a_sample_needs_all_three_joint_frames_and_the_gripper_frame() -> None:
    tracker = FeedbackTracker(generation=4)
    out = [tracker.add(f, stamp=10.0 + i * 1e-4, now=5.0) for i, f in enumerate(cycle(0.2))]
    assert out[:3] == [None, None, None]
    sample = out[3]
    assert sample.positions == pytest.approx((0.2, 0.3, -0.2, 0.5, 0.6, 0.7, 0.002))
    assert sample.stamp == 10.0  # receive time of the cycle's first frame
    assert sample.generation == 4 and sample.velocities == () and sample.efforts == ()


def test_a_lost_frame_never_mixes_two_cycles() -> None:
    tracker = FeedbackTracker()
    first = cycle(0.1)
    for f in first[:2]:  # 0x2A7 and 0x2A8 of this cycle are lost
        assert tracker.add(f, 1.0, 1.0) is None
    samples = [tracker.add(f, 2.0, 2.0) for f in cycle(0.2)]
    assert samples[-1].positions == pytest.approx((0.2, 0.3, -0.2, 0.5, 0.6, 0.7, 0.002))
    assert samples[-1].stamp == 2.0
    assert tracker.restarted_cycles == 1


def test_cycle_assembler_is_order_agnostic() -> None:
    asm: CycleAssembler[str] = CycleAssembler(3)
    assert asm.add(2, "c", 1.0) is None and asm.add(0, "a", 1.1) is None
    assert asm.add(1, "b", 1.2) == (["a", "b", "c"], 1.0)
    assert asm.completed == 1 and asm.restarted == 0


def test_driver_frames_add_velocity_effort_and_enable_state() -> None:
    tracker = FeedbackTracker()
    for m in range(1, 7):
        tracker.add(DriverHighSpeed(m, 0.1 * m, 1.0, 0), 0.0, 0.0)
        tracker.add(DriverLowSpeed(m, 24.0, 30, 30, 0x40 if m != 3 else 0x00, 0.0), 0.0, 0.0)
    assert tracker.enabled is False  # motor 3 reports disabled
    sample = [tracker.add(f, 0.0, 0.0) for f in cycle(0.0)][-1]
    assert sample.velocities[:6] == pytest.approx((0.1, 0.2, 0.3, 0.4, 0.5, 0.6))
    assert math.isnan(sample.velocities[6])
    assert sample.efforts == pytest.approx((1.18125,) * 3 + (0.95844,) * 3 + (0.5,))


def test_leader_frames_become_samples_and_mark_teleop_active() -> None:
    leader = LeaderObserver(timeout_s=0.5)
    assert not leader.active(now=0.0)
    assert leader.add(GripperCommand(0.03), 1.0, now=1.0) is None
    frames = [JointCommand(0, 0.1, 0.2), JointCommand(1, -0.3, 0.4), JointCommand(2, 0.5, 0.6)]
    out = [leader.add(f, 1.0, now=1.0) for f in frames]
    assert out[-1].positions == pytest.approx((0.1, 0.2, -0.3, 0.4, 0.5, 0.6, 0.03))
    assert leader.active(now=1.5) and not leader.active(now=1.51)
    assert leader.frames == 4


def test_leader_gripper_is_unknown_until_sent() -> None:
    leader = LeaderObserver()
    frames = [JointCommand(p, 0.0, 0.0) for p in range(3)]
    assert math.isnan([leader.add(f, 0.0, 0.0) for f in frames][-1].positions[6])
