"""`audio-vla record` driving a real graph: unattended episodes, and the keys in a terminal."""

from __future__ import annotations

import os
import pty
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import yaml

from support.processes import wait_for

AUDIO_VLA = str(Path(sys.executable).parent / "audio-vla")
WORKSPACE = Path(__file__).resolve().parents[2] / "ros2_ws"


def graph_profile(tmp_path: Path) -> Path:
    """Sensors and a recorder: the recording half of the teleop profiles, with no arm."""
    path = tmp_path / "record_graph.yaml"
    path.write_text(
        textwrap.dedent("""\
        nodes:
          - name: camera
            package: audio_vla_core
            executable: signal_generator_node
            namespace: /cameras/wrist
            params: signal_generator.yaml
            remappings: {audio: /contact_mic/audio}
          - name: recorder
            package: audio_vla_core
            executable: recorder_node
            params: recorder.yaml
            parameters:
              topics: [/cameras/wrist/image_raw, /contact_mic/audio]
        """)
    )
    return path


def bags(root: Path) -> list[Path]:
    return sorted(p.parent for p in root.glob("S5GO/*/*/metadata.yaml"))


def test_unattended_episodes(tmp_path, ros_env):
    out = tmp_path / "bags"
    proc = subprocess.run(
        [
            AUDIO_VLA,
            "record",
            "--task",
            "S5GO",
            "--instruction",
            "scoop 5 g",
            "--profile",
            str(graph_profile(tmp_path)),
            "--episodes",
            "2",
            "--duration",
            "2",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env=ros_env,
        cwd=WORKSPACE.parent,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "2 episode(s) recorded, 2 successful" in proc.stdout
    found = bags(out)
    assert len(found) == 2
    for folder in found:
        meta = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        assert meta["custom_data"]["audio_vla.success"] == "true"
        assert meta["custom_data"]["audio_vla.instruction"] == "scoop 5 g"
        counts = {
            t["topic_metadata"]["name"]: t["message_count"]
            for t in meta["topics_with_message_count"]
        }
        assert counts["/contact_mic/audio"] >= 40 and counts["/cameras/wrist/image_raw"] >= 50
    assert list(out.glob("record-*.log")), "node logs go to a file beside the bags"


def test_keys_in_a_terminal(tmp_path, ros_env):
    out = tmp_path / "bags"
    pid, fd = pty.fork()
    if pid == 0:
        os.chdir(WORKSPACE.parent)
        os.execve(
            AUDIO_VLA,
            [
                AUDIO_VLA,
                "record",
                "--task",
                "S5GO",
                "--instruction",
                "scoop",
                "--profile",
                str(graph_profile(tmp_path)),
                "--episodes",
                "2",
                "--out",
                str(out),
            ],
            {**ros_env, "COLUMNS": "160", "TERM": "xterm"},
        )
    screen = bytearray()

    def read_for(seconds: float) -> str:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            try:
                import select

                if select.select([fd], [], [], 0.1)[0]:
                    screen.extend(os.read(fd, 65536))
            except OSError:
                break
        return screen.decode(errors="replace")

    try:
        wait_for(lambda: "[s] start" in read_for(0.2), 60, "the live table")
        os.write(fd, b"s")
        wait_for(lambda: "recording S5GO_" in read_for(0.2), 20, "the first episode")
        read_for(1.5)
        os.write(fd, b"r")  # discard the take and start again
        wait_for(lambda: "discarded S5GO_" in read_for(0.2), 20, "re-record")
        read_for(1.5)
        os.write(fd, b"y")
        wait_for(lambda: "success:" in read_for(0.2), 20, "stop as success")
        os.write(fd, b"s")
        read_for(1.5)
        os.write(fd, b"n")
        wait_for(
            lambda: "2 episode(s) recorded, 1 successful" in read_for(0.2),
            30,
            "the summary",
            on_fail=lambda: screen.decode(errors="replace")[-1500:],
        )
    finally:
        status = None
        deadline = time.monotonic() + 30
        while status is None and time.monotonic() < deadline:
            done, code = os.waitpid(pid, os.WNOHANG)
            status = code if done else None
            time.sleep(0.1)
        if status is None:
            os.kill(pid, signal.SIGTERM)  # stops the graph it started, unlike SIGKILL
            time.sleep(8)
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            print(screen.decode(errors="replace")[-3000:])
    assert status is not None and os.waitstatus_to_exitcode(status) == 0
    assert len(bags(out)) == 2
    assert len(list((out / ".discarded").iterdir())) == 1
    outcomes = sorted(
        yaml.safe_load((b / "metadata.yaml").read_text())["rosbag2_bagfile_information"][
            "custom_data"
        ]["audio_vla.success"]
        for b in bags(out)
    )
    assert outcomes == ["false", "true"]


def test_no_terminal_and_no_duration_is_one_line(tmp_path, ros_env):
    proc = subprocess.run(
        [AUDIO_VLA, "record", "--task", "S5GO", "--instruction", "x", "--attach"],
        capture_output=True,
        text=True,
        timeout=30,
        env=ros_env,
        stdin=subprocess.DEVNULL,
    )
    assert proc.returncode == 2
    assert "no terminal to read keys from: give --duration S" in proc.stderr
    assert "Traceback" not in proc.stderr


def record_cli(ros_env, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [AUDIO_VLA, "record", "--task", "S5GO", "--instruction", "x", "--duration", "1", *args],
        capture_output=True, text=True, timeout=30, env=ros_env,
    )


def test_out_with_attach_is_refused_with_the_way_to_do_it(tmp_path, ros_env):
    proc = record_cli(ros_env, "--attach", "--out", str(tmp_path))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "an attached recorder writes to its own output_dir" in proc.stderr
    assert "--set recorder.output_dir=DIR" in proc.stderr


def test_set_reaches_the_profile_record_starts(tmp_path, ros_env):
    attached = record_cli(ros_env, "--attach", "--set", "workcell.task=S5GO")
    assert attached.returncode == 2 and "give it to `audio-vla up PROFILE --set" in attached.stderr
    proc = record_cli(ros_env, "--profile", "workcell-teleop", "--out", str(tmp_path),
                      "--set", "nosuch.task=S5GO")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "nosuch" in proc.stderr, proc.stderr


def test_sigterm_closes_the_episode_and_the_graph(spawn, tmp_path, ros_env):
    out = tmp_path / "bags"
    profile = graph_profile(tmp_path)
    proc = spawn(
        [
            AUDIO_VLA,
            "record",
            "--task",
            "S5GO",
            "--instruction",
            "x",
            "--profile",
            str(profile),
            "--duration",
            "60",
            "--out",
            str(out),
        ],
        name="record",
        env={**ros_env, "COLUMNS": "160"},
    )
    wait_for(lambda: "recording S5GO_" in proc.output(), 60, "the episode", on_fail=proc.output)
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 0
    (folder,) = bags(out)
    meta = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["custom_data"]["audio_vla.notes"] == "quit while recording"
    # The graph's nodes carry the run folder, named after the profile, in their command lines.
    marker = f"audio-vla-{profile.stem}-".encode()
    leftovers = []
    for entry in Path("/proc").iterdir():
        try:
            if entry.name.isdigit() and marker in (entry / "cmdline").read_bytes():
                leftovers.append(entry.name)
        except OSError:
            continue
    assert not leftovers, f"nodes left running: {leftovers}"
