"""policy_node on a tiny checkpoint, fed by real sensor nodes in other processes."""

from __future__ import annotations

import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import soundfile as sf
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from audio_vla_core.ros import qos
from support.checkpoints import HIGH, LOW, tiny_checkpoint
from support.graph import diagnostics_of
from support.processes import wait_for
from support.rates import WHOLE_GRAPH_RERUN

BIN = Path(sys.executable).parent
NAMES = ["joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "gripper"]


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory) -> Path:
    return tiny_checkpoint(tmp_path_factory.mktemp("policy") / "tiny")


@pytest.fixture
def sensors(spawn, probe, tmp_path):
    """Two cameras (320x240 test patterns: the model sees 224 px), contact audio from a looping
    file, joints at 200 Hz."""
    for cam in ("third_person", "wrist"):
        spawn(
            [
                str(BIN / "signal_generator_node"),
                "--ros-args",
                "-r",
                f"__ns:=/cameras/{cam}",
                "-r",
                "audio:=/unused/audio",
                "-p",
                "width:=320",
                "-p",
                "height:=240",
            ],
            name=cam,
        )
    wav = tmp_path / "contact.wav"
    sf.write(
        wav,
        np.random.default_rng(0).uniform(-0.3, 0.3, (44100, 2)).astype(np.float32),
        44100,
        subtype="FLOAT",
    )
    mic = spawn(
        [str(BIN / "contact_mic_node"), "--ros-args", "-p", f"file:={wav}", "-p", "loop:=true"],
        name="contact_mic",
    )
    publisher = probe.node.create_publisher(JointState, "/piper/joint_states", qos.AUDIO)
    stop = threading.Event()

    def publish() -> None:
        while not stop.is_set():
            msg = JointState(name=NAMES, position=[0.1, 1.0, -1.0, 0.2, 0.3, 0.4, 0.03])
            msg.header.stamp = probe.node.get_clock().now().to_msg()
            publisher.publish(msg)
            time.sleep(0.005)

    thread = threading.Thread(target=publish, daemon=True)
    thread.start()
    yield mic
    stop.set()
    thread.join()


def start_policy(spawn, checkpoint: Path, *params: str):
    args = [a for p in params for a in ("-p", p)]
    return spawn(
        [
            str(BIN / "policy_node"),
            "--ros-args",
            "-p",
            f"checkpoint:={checkpoint}",
            "-p",
            "instruction:=pick up the red cup",
            *args,
        ],
        name="policy",
    )


@WHOLE_GRAPH_RERUN
def test_chunks_on_the_25_hz_grid(spawn, probe, sensors, checkpoint):
    """A chunk every 2nd tick: on 2 shared cores the tiny model's forward (27 ms alone, 30-50 ms
    beside the sensor processes) does not reliably fit one 40 ms tick, but fits two."""
    chunks = probe.subscribe(JointTrajectory, "/policy/action_chunk", 10)
    diagnostics = diagnostics_of(probe, suffix=": policy")
    policy = start_policy(spawn, checkpoint, "replan_every:=2")
    wait_for(lambda: len(chunks) >= 5, 60, "the first chunks", on_fail=policy.output)
    n0, t0 = len(chunks), time.monotonic()
    time.sleep(6.0)
    msgs = list(chunks.messages)[n0:]
    rate = len(msgs) / (time.monotonic() - t0)
    print(f"{rate:.2f} chunks/s; policy diagnostics {diagnostics()}")
    assert rate == pytest.approx(12.5, abs=1.0), f"{rate:.1f} chunks/s; {diagnostics()}"
    for msg in msgs[:10]:
        assert msg.joint_names == NAMES and len(msg.points) == 25
        offsets = [p.time_from_start.sec + p.time_from_start.nanosec / 1e9 for p in msg.points]
        np.testing.assert_allclose(offsets, np.arange(25) * 0.04, atol=1e-9)
        positions = np.array([p.positions for p in msg.points])
        assert positions.shape == (25, 7)
        assert np.all(positions >= LOW - 1e-5) and np.all(positions <= HIGH + 1e-5)
    stamps = np.array([m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in msgs])
    steps = np.diff(stamps)
    assert np.all(steps % 40_000_000 == 0), "observation times off the 25 Hz grid"
    assert np.all(steps > 0) and np.median(steps) == 80_000_000
    assert "warm-up forward" in policy.output() and "Traceback" not in policy.output()


def test_stale_audio_means_no_chunk_and_a_diagnostic(spawn, probe, sensors, checkpoint):
    chunks = probe.subscribe(JointTrajectory, "/policy/action_chunk", 10)
    diagnostics = diagnostics_of(probe, suffix=": policy")
    policy = start_policy(spawn, checkpoint, "replan_every:=2")
    wait_for(lambda: len(chunks) >= 5, 60, "the first chunks", on_fail=policy.output)
    sensors.send_signal(signal.SIGKILL)  # the contact microphone goes silent
    time.sleep(0.5)
    n = len(chunks)
    time.sleep(1.5)
    assert len(chunks) == n, "chunks published on stale audio"

    message = wait_for(lambda: (d := diagnostics()) and d["level"] == bytes([1]) and d["message"],
                       5, "a WARN diagnostic from the policy")
    assert "no chunk: audio ends" in message and "before the tick (limit 100 ms)" in message
    assert "no chunk: audio ends" in policy.output()


def test_missing_checkpoint_is_one_line(spawn, tmp_path):
    policy = start_policy(spawn, tmp_path / "nope")
    assert policy.wait(timeout=60) == 2
    out = policy.output()
    assert "Traceback" not in out and "nope" in out
