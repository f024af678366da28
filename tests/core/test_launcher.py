"""`audio-vla up` end to end: real node processes, cross-process topics, crashes, respawn,
shutdown. Every test starts its own profile copy, so its processes can be found by name."""

from __future__ import annotations

import os
import shutil
import signal
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Image

from audio_vla_core.ros.conversions import msg_to_audio, msg_to_image
from audio_vla_core.signals import pattern_image, read_counter, tone
from audio_vla_msgs.msg import AudioChunk
from support.processes import wait_for
from support.rates import fitted_rate

REPO = Path(__file__).resolve().parents[2]
WORKSPACE = REPO / "ros2_ws"
AUDIO_VLA = str(Path(sys.executable).parent / "audio-vla")


def processes_matching(marker: str) -> list[int]:
    """PIDs whose command line contains ``marker`` (the run's unique profile name)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if marker.encode() in (entry / "cmdline").read_bytes():
                    found.append(int(entry.name))
            except OSError:
                continue
    return [p for p in found if p != os.getpid()]


def unique_profile(tmp_path: Path, source: str | None = None, text: str | None = None) -> Path:
    name = f"run_{os.getpid()}_{time.monotonic_ns() % 10**9}"
    path = tmp_path / f"{name}.yaml"
    if source:
        shutil.copy(WORKSPACE / "launch" / f"{source}.yaml", path)
    else:
        path.write_text(textwrap.dedent(text or ""))
    return path


def script(tmp_path: Path, name: str, body: str) -> Path:
    path = tmp_path / name
    path.write_text(f"#!{sys.executable}\n" + textwrap.dedent(body))
    path.chmod(0o755)
    return path


def up(spawn, profile: Path, *extra: str):
    return spawn([AUDIO_VLA, "up", str(profile), "--workspace", str(WORKSPACE), *extra], name="up")


def test_smoke_profile_carries_image_and_audio_across_processes(spawn, probe, tmp_path):
    profile = unique_profile(tmp_path, "smoke")
    # Room for bursts: on a loaded machine this process may miss a few frame periods.
    deep = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
    images = probe.subscribe(Image, "/cameras/third_person/image_raw", deep, raw=True)
    chunks = probe.subscribe(AudioChunk, "/contact_mic/audio", deep)
    t0 = time.monotonic()
    launcher = up(spawn, profile)
    wait_for(
        lambda: len(images) and len(chunks),
        20,
        "first image and audio chunk",
        on_fail=launcher.output,
    )
    first_data_s = time.monotonic() - t0
    time.sleep(4.0)
    n_img, n_aud = len(images), len(chunks)

    # Content: every image equals the pattern of its burned-in counter; audio equals the tone.
    image_msgs = [deserialize_message(m, Image) for m in images.messages[:n_img]]
    for msg in image_msgs:
        assert (msg.height, msg.width, msg.encoding, msg.step) == (480, 640, "rgb8", 1920)
        image = msg_to_image(msg)
        np.testing.assert_array_equal(image, pattern_image(read_counter(image)))
    counters = [read_counter(msg_to_image(m)) for m in image_msgs]
    assert np.all(np.diff(counters) == 1), "images lost or reordered between processes"
    firsts = []
    for msg in chunks.messages[:n_aud]:
        assert (msg.sample_rate, msg.channels, msg.frames, len(msg.data)) == (44100, 2, 1764, 3528)
        expected = tone(msg.first_frame, 1764, channels=2, sample_rate=44100, freq_hz=440.0)
        np.testing.assert_array_equal(msg_to_audio(msg), expected)
        firsts.append(msg.first_frame)
    assert np.all(np.diff(firsts) == 1764), "audio chunks lost between processes"

    # Rates measured on arrival at this process.
    img_rate = fitted_rate(images.arrivals[:n_img])
    aud_rate = fitted_rate(chunks.arrivals[:n_aud])
    assert img_rate == pytest.approx(30.0, abs=1.5)
    assert aud_rate == pytest.approx(25.0, abs=1.0)
    print(
        f"first data {first_data_s:.2f} s after `up`; {img_rate:.2f} fps, {aud_rate:.2f} chunks/s"
    )

    t_stop = time.monotonic()
    launcher.send_signal(signal.SIGINT)
    assert launcher.wait(timeout=6) == 0
    assert time.monotonic() - t_stop < 5.0
    out = launcher.output()
    assert "received SIGINT; stopping 2 nodes" in out
    assert "third_person_camera (exited with code 0), topic_monitor (exited with code 0)" in out
    assert "Traceback" not in out
    assert processes_matching(profile.stem) == []


def test_crash_is_reported_and_stops_the_rest(spawn, tmp_path):
    steady = script(
        tmp_path,
        "steady",
        """\
        import signal, sys, time
        signal.signal(signal.SIGINT, lambda *_: (print("steady got SIGINT"), sys.exit(0)))
        print("steady up")
        while True:
            time.sleep(0.1)
        """,
    )
    crasher = script(
        tmp_path,
        "crasher",
        """\
        import sys, time
        for i in range(1, 26):
            print(f"line {i}")
        time.sleep(1.0)
        sys.exit(3)
        """,
    )
    profile = unique_profile(
        tmp_path,
        text=f"""\
        nodes:
          - {{name: steady, package: tests, executable: {steady}}}
          - {{name: crasher, package: tests, executable: {crasher}}}
        """,
    )
    launcher = up(spawn, profile)
    assert launcher.wait(timeout=15) == 1
    out = launcher.output()
    assert "node 'crasher' exited with code 3 after" in out
    report = out.split("its last log lines:", 1)[1]
    assert "    line 25" in report and "    line 6\n" in report
    assert "    line 5\n" not in report  # only the last 20 lines
    assert "steady got SIGINT" in out
    assert "steady (exited with code 0)" in out
    assert processes_matching(profile.stem) == []


def test_respawn_until_the_limit(spawn, tmp_path):
    runs = tmp_path / "runs.txt"
    flaky = script(
        tmp_path,
        "flaky",
        f"""\
        import sys
        with open({str(runs)!r}, "a") as f:
            f.write("run\\n")
        print("flaky failing")
        sys.exit(5)
        """,
    )
    profile = unique_profile(
        tmp_path,
        text=f"""\
        nodes:
          - name: flaky
            package: tests
            executable: {flaky}
            respawn: true
            respawn_delay: 0.2
            max_respawns: 2
        """,
    )
    launcher = up(spawn, profile)
    assert launcher.wait(timeout=15) == 1
    out = launcher.output()
    assert runs.read_text().count("run") == 3
    assert "node 'flaky' exited with code 5" in out
    assert "respawning in 0.2 s (1/2)" in out and "respawning in 0.2 s (2/2)" in out
    assert "used up its respawns" in out


def test_respawn_recovers_a_node(spawn, tmp_path):
    marker = tmp_path / "first-run-done"
    node = script(
        tmp_path,
        "recovering",
        f"""\
        import pathlib, signal, sys, time
        marker = pathlib.Path({str(marker)!r})
        if not marker.exists():
            marker.touch()
            sys.exit(7)
        signal.signal(signal.SIGINT, lambda *_: sys.exit(0))
        print("second run up")
        while True:
            time.sleep(0.1)
        """,
    )
    profile = unique_profile(
        tmp_path,
        text=f"""\
        nodes:
          - name: recovering
            package: tests
            executable: {node}
            respawn: true
            respawn_delay: 0.3
        """,
    )
    launcher = up(spawn, profile, "--duration", "3")
    assert launcher.wait(timeout=15) == 0
    out = launcher.output()
    assert "respawning node 'recovering'" in out
    assert "second run up" in out
    assert "--duration 3 s reached" in out


def test_shutdown_escalates_to_sigkill_within_5_s(spawn, tmp_path):
    grandchild_pid = tmp_path / "grandchild.pid"
    stubborn = script(
        tmp_path,
        "stubborn",
        f"""\
        import signal, subprocess, time
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        child = subprocess.Popen(["sleep", "1000"])
        open({str(grandchild_pid)!r}, "w").write(str(child.pid))
        print("stubborn up", flush=True)
        while True:
            time.sleep(0.1)
        """,
    )
    profile = unique_profile(
        tmp_path,
        text=f"""\
        nodes:
          - {{name: stubborn, package: tests, executable: {stubborn}}}
        """,
    )
    launcher = up(spawn, profile)
    wait_for(lambda: "stubborn up" in launcher.output(), 10, "stubborn node start")
    t0 = time.monotonic()
    launcher.send_signal(signal.SIGTERM)
    assert launcher.wait(timeout=8) == 0
    assert time.monotonic() - t0 < 5.0
    out = launcher.output()
    assert "stubborn ignored SIGINT" in out and "stubborn ignored SIGTERM" in out
    assert "stubborn (was killed by SIGKILL)" in out
    pid = int(grandchild_pid.read_text())
    assert (
        not Path(f"/proc/{pid}").exists() or "Z" in Path(f"/proc/{pid}/stat").read_text().split()[2]
    )


def test_plain_programs_are_stopped_after_the_nodes(spawn, tmp_path):
    events = tmp_path / "events"
    body = f"""\
        import signal, sys, time
        name = sys.argv[1]
        def stop(*_):
            if name == "node":
                time.sleep(0.5)  # a node that takes a while to close its device
            open({str(events)!r}, "a").write(f"{{name}} {{time.monotonic()}}\\n")
            sys.exit(0)
        signal.signal(signal.SIGINT, stop)
        print(name, "up", flush=True)
        while True:
            time.sleep(0.05)
        """
    program = script(tmp_path, "program", body)
    profile = unique_profile(
        tmp_path,
        text=f"""\
        nodes:
          - {{name: device, package: tests, executable: {program}, args: [device], ros: false}}
          - {{name: node, package: tests, executable: {program}, args: [node]}}
        """,
    )
    launcher = up(spawn, profile)
    wait_for(lambda: "node up" in launcher.output() and "device up" in launcher.output(), 10,
             "both programs up")
    launcher.send_signal(signal.SIGINT)
    assert launcher.wait(timeout=10) == 0
    order = [line.split()[0] for line in events.read_text().splitlines()]
    assert order == ["node", "device"]


def test_node_config_error_is_one_line(spawn, tmp_path):
    profile = unique_profile(tmp_path, "smoke")
    launcher = up(spawn, profile, "--set", "third_person_camera.fps=-3")
    assert launcher.wait(timeout=20) == 1
    out = launcher.output()
    assert (
        "error: node 'third_person_camera': fps must be >= 0.01 and <= 1000, got -3.0" in out
    )
    assert "node 'third_person_camera' exited with code 2" in out
    assert "Traceback" not in out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["up", "no_such_profile"], "unknown profile 'no_such_profile'; available:"),
        (
            ["up", "smoke", "--set", "topic_monitor.report_period=abc"],
            "parameter 'report_period' must be a number (like 1.0), got 'abc'",
        ),
        (
            ["up", "smoke", "--set", "topic_monitor.bogus=1"],
            "node 'topic_monitor' has no parameter 'bogus'",
        ),
        (["up", "smoke", "--duration", "-1"], "--duration must be a finite number of seconds > 0"),
    ],
)
def test_user_mistakes_are_one_line_errors(spawn, args, message):
    proc = spawn([AUDIO_VLA, *args, "--workspace", str(WORKSPACE)], name="cli")
    assert proc.wait(timeout=20) == 2
    out = proc.output()
    assert message in out
    assert "Traceback" not in out
    assert len(out.strip().splitlines()) == 1


def test_missing_executable_starts_nothing(spawn, tmp_path):
    profile = unique_profile(
        tmp_path,
        text="""\
        nodes:
          - {name: ghost, package: ghost_pkg, executable: ghost_node}
        """,
    )
    proc = up(spawn, profile)
    assert proc.wait(timeout=20) == 2
    out = proc.output()
    assert "node 'ghost': executable 'ghost_node' of package 'ghost_pkg' is not installed" in out
    assert "Traceback" not in out


def test_node_started_directly_applies_the_dds_profile(spawn, probe, ros_env):
    """Without the 16 MB SHM segment a third of 640x480 frames are lost; the node must apply
    the packaged profile itself when started by hand, not only under the launcher."""
    env = {k: v for k, v in ros_env.items() if k != "FASTRTPS_DEFAULT_PROFILES_FILE"}
    images = probe.subscribe(Image, "/image_raw")
    node = spawn([str(Path(sys.executable).parent / "signal_generator_node")], env=env)
    wait_for(
        lambda: len(images) >= 5, 20, "images from a directly started node", on_fail=node.output
    )
    time.sleep(3.0)
    counters = [read_counter(msg_to_image(m)) for m in list(images.messages)]
    expected = counters[-1] - counters[0] + 1
    lost = 1 - len(counters) / expected
    assert lost < 0.02, f"lost {lost:.0%} of {expected} frames"
