"""Action chunk -> JointTrajectory: the stamp and point times the driver schedules by."""

from __future__ import annotations

import numpy as np

from audio_vla_core.ros.conversions import chunk_to_msg


def test_points_are_due_one_period_apart_from_the_observation_stamp() -> None:
    chunk = np.arange(30 * 7, dtype=np.float32).reshape(30, 7) / 100
    msg = chunk_to_msg(chunk, 1_797_000_000_123_456_789, [f"j{i}" for i in range(7)], 0.04)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1_797_000_000, 123_456_789)
    assert msg.joint_names == [f"j{i}" for i in range(7)] and len(msg.points) == 30
    times = [(p.time_from_start.sec, p.time_from_start.nanosec) for p in msg.points]
    assert times[:3] == [(0, 0), (0, 40_000_000), (0, 80_000_000)]
    assert times[25] == (1, 0) and times[29] == (1, 160_000_000)
    np.testing.assert_array_equal(np.array([p.positions for p in msg.points]),
                                  chunk.astype(np.float64))
