"""`audio-vla bag info|check|recover` on bags with known contents and known defects."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
from rclpy.qos import QoSProfile

from audio_vla_core.recording import types
from audio_vla_core.recording.metadata import qos_dicts
from audio_vla_core.recording.writer import EpisodeWriter

AUDIO_VLA = str(Path(sys.executable).parent / "audio-vla")
T0 = 1_800_000_000_000_000_000
QOS = qos_dicts([QoSProfile(depth=10)])


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [AUDIO_VLA, *args],
        capture_output=True,
        text=True,
        timeout=60,
        env={"COLUMNS": "200", "PATH": "/usr/bin:/bin"},
    )


def stamp(store, t_ns: int):
    Time = store.types["builtin_interfaces/msg/Time"]
    Header = store.types["std_msgs/msg/Header"]
    return Header(stamp=Time(sec=t_ns // 10**9, nanosec=t_ns % 10**9), frame_id="")


def write_bag(folder: Path, *, skip_chunk: int | None = None, skip_frames=(), leader_until_s=2.0):
    store = types.typestore()
    Chunk = store.types["audio_vla_msgs/msg/AudioChunk"]
    Image = store.types["sensor_msgs/msg/Image"]
    JointState = store.types["sensor_msgs/msg/JointState"]
    with EpisodeWriter(folder, {"audio_vla.task": "EAWM"}) as w:
        w.add_topic("/contact_mic/audio", Chunk.__msgtype__, QOS)
        w.add_topic("/cameras/wrist/image_raw", Image.__msgtype__, QOS)
        w.add_topic("/piper/joint_states", JointState.__msgtype__, QOS)
        w.add_topic("/teleop/leader_joint_states", JointState.__msgtype__, QOS)
        for k in range(50):  # 2 s of audio
            if k != skip_chunk:
                t = T0 + k * 40_000_000
                msg = Chunk(
                    header=stamp(store, t),
                    sample_rate=44100,
                    channels=2,
                    first_frame=k * 1764,
                    frames=1764,
                    data=np.zeros(3528, np.float32),
                )
                w.write(
                    "/contact_mic/audio",
                    t + 40_000_000,
                    store.serialize_cdr(msg, Chunk.__msgtype__),
                )
        for k in range(60):  # 2 s of 30 fps frames
            if k not in skip_frames:
                t = T0 + k * 33_333_333
                msg = Image(
                    header=stamp(store, t),
                    height=1,
                    width=1,
                    encoding="rgb8",
                    is_bigendian=0,
                    step=3,
                    data=np.zeros(3, np.uint8),
                )
                w.write("/cameras/wrist/image_raw", t, store.serialize_cdr(msg, Image.__msgtype__))
        for k in range(400):  # 200 Hz
            t = T0 + k * 5_000_000
            msg = JointState(
                header=stamp(store, t),
                name=["joint1"],
                position=np.zeros(1),
                velocity=np.zeros(0),
                effort=np.zeros(0),
            )
            data = store.serialize_cdr(msg, JointState.__msgtype__)
            w.write("/piper/joint_states", t, data)
            if t < T0 + leader_until_s * 1e9:
                w.write("/teleop/leader_joint_states", t, data)
    return folder


def test_info_lists_topics_and_episode(tmp_path):
    folder = write_bag(tmp_path / "ep")
    out = cli("bag", "info", str(folder))
    assert out.returncode == 0, out.stderr
    assert "/contact_mic/audio" in out.stdout and "audio_vla_msgs/msg/AudioChunk" in out.stdout
    assert "audio_vla.task: EAWM" in out.stdout
    line = next(x for x in out.stdout.splitlines() if "/piper/joint_states" in x)
    assert "400" in line and "200.00" in line


def test_check_passes_a_sound_bag(tmp_path):
    out = cli("bag", "check", str(write_bag(tmp_path / "ep")))
    assert out.returncode == 0, out.stdout + out.stderr
    assert "no gaps or drops" in out.stdout and "coverage of 25 Hz steps: 100.0%" in out.stdout


def test_check_finds_audio_gaps_camera_drops_and_missing_leader(tmp_path):
    folder = write_bag(tmp_path / "ep", skip_chunk=20, skip_frames=(30, 31, 32), leader_until_s=1.0)
    out = cli("bag", "check", str(folder))
    assert out.returncode == 1
    text = " ".join(out.stdout.split())
    assert "1 audio gap(s), 1764 frames missing" in text
    assert "about 3 frame(s) dropped in 1 gap(s)" in text
    assert "leader/follower states cover only 50% of the control steps" in text


def test_check_reports_a_topic_that_recorded_nothing(tmp_path):
    out = cli("bag", "check", str(write_bag(tmp_path / "ep", leader_until_s=0.0)))
    assert out.returncode == 1
    text = " ".join(out.stdout.split())
    assert "/teleop/leader_joint_states: no messages recorded" in text
    assert "leader/follower states cover only 0% of the control steps" in text


def test_a_bag_without_metadata_points_to_recover(tmp_path):
    folder = write_bag(tmp_path / "ep")
    (folder / "metadata.yaml").unlink()
    out = cli("bag", "info", str(folder))
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert (
        f"has no metadata.yaml; if its recorder died, run `audio-vla bag recover {folder}`"
        in out.stderr
    )
    fixed = cli("bag", "recover", str(folder))
    assert fixed.returncode == 0
    assert "was complete; metadata.yaml rewritten, 910 messages" in fixed.stdout
    assert cli("bag", "check", str(folder)).returncode == 0


def test_not_a_bag(tmp_path):
    out = cli("bag", "recover", str(tmp_path))
    assert out.returncode == 2 and f"{tmp_path} holds no .mcap file" in out.stderr
