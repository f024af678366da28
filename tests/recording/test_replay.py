"""`audio-vla replay`: a bag's messages arrive in another process on their recorded timing."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from audio_vla_core.recording import types
from audio_vla_core.recording.metadata import qos_dicts
from audio_vla_core.recording.writer import EpisodeWriter
from support.processes import wait_for

AUDIO_VLA = str(Path(sys.executable).parent / "audio-vla")
T0 = 1_800_000_000_000_000_000


def recorded_bag(folder: Path) -> list[int]:
    """/chatter at irregular, known intervals (5 to 60 ms) over 2 s; returns the log times."""
    store = types.typestore()
    rng = np.random.default_rng(4)
    times = (T0 + np.cumsum(rng.integers(5, 60, size=60)) * 1_000_000).tolist()
    with EpisodeWriter(folder, {"audio_vla.task": "t"}) as w:
        w.add_topic("/chatter", "std_msgs/msg/String", qos_dicts([QoSProfile(depth=10)]))
        for i, t in enumerate(times):
            w.write(
                "/chatter",
                t,
                store.serialize_cdr(
                    store.types["std_msgs/msg/String"](data=str(i)), "std_msgs/msg/String"
                ),
            )
    return times


def test_replay_keeps_the_recorded_intervals(probe, ros_env, tmp_path):
    times = recorded_bag(tmp_path / "ep")
    received = probe.subscribe(String, "/chatter", QoSProfile(depth=100))
    clocks = probe.subscribe(Clock, "/clock", QoSProfile(depth=100))
    time.sleep(0.5)
    proc = subprocess.run(
        [AUDIO_VLA, "replay", str(tmp_path / "ep")],
        capture_output=True,
        text=True,
        timeout=60,
        env=ros_env,
    )
    assert proc.returncode == 0, proc.stderr
    assert "replayed 60 messages of 1 topics" in proc.stdout
    # Messages published before discovery has finished on the subscriber's side can be lost
    # (seen: up to the first ~0.6 s under pytest, none from a plain script); the order and the
    # timing of everything that arrives are checked.
    wait_for(lambda: len(received) and received.messages[-1].data == "59", 5, "the last message")
    indices = [int(m.data) for m in received.messages]
    assert indices == list(range(indices[0], 60)) and len(indices) >= 30
    recorded_s = np.diff(np.array(times)[indices]) / 1e9
    errors_ms = np.abs(np.diff(received.arrivals) - recorded_s) * 1e3
    print(
        f"{len(indices)} of 60 delivered; interval error p50 {np.percentile(errors_ms, 50):.2f} "
        f"ms, p95 {np.percentile(errors_ms, 95):.2f} ms, max {errors_ms.max():.2f} ms"
    )
    assert np.percentile(errors_ms, 50) < 0.5 and np.percentile(errors_ms, 90) < 2.0
    bag_times = {c.clock.sec * 10**9 + c.clock.nanosec for c in clocks.messages}
    # /clock carries each message's bag time, from the first /clock that discovery let through
    # (its subscription can match later than /chatter's).
    clocked = {times[i] for i in indices if times[i] >= min(bag_times)}
    assert clocked <= bag_times and len(clocked) >= 30


def test_rate_scales_the_timing(probe, ros_env, tmp_path):
    times = recorded_bag(tmp_path / "ep")
    t0 = time.monotonic()
    proc = subprocess.run(
        [AUDIO_VLA, "replay", str(tmp_path / "ep"), "--rate", "4", "--no-clock"],
        capture_output=True,
        text=True,
        timeout=60,
        env=ros_env,
    )
    assert proc.returncode == 0, proc.stderr
    played = float(proc.stdout.split(" in ")[1].split(" s")[0])
    assert abs(played - (times[-1] - times[0]) / 1e9 / 4) < 0.05
    assert time.monotonic() - t0 < 30


def test_unknown_topic_is_one_line(ros_env, tmp_path):
    recorded_bag(tmp_path / "ep")
    proc = subprocess.run(
        [AUDIO_VLA, "replay", str(tmp_path / "ep"), "--topics", "/nope"],
        capture_output=True,
        text=True,
        timeout=60,
        env=ros_env,
    )
    assert proc.returncode == 2
    assert "has no topic /nope; it has /chatter" in proc.stderr and "Traceback" not in proc.stderr
