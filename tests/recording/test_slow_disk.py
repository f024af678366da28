"""A disk slower than the stream: the recorder's queue stops at its limit and what does not fit
is dropped and counted, so its memory stays under 500 MB, and the bag keeps what was written."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import yaml
from rosbags.highlevel import AnyReader

from audio_vla_core.recording import types
from audio_vla_msgs.srv import StartEpisode, StopEpisode
from support.processes import wait_for

BIN = Path(sys.executable).parent
SLOW_DISK = Path(__file__).resolve().parents[1] / "support" / "slow_disk"
CAMERAS = ("third_person", "wrist")
LIMIT_MB = 500


def status_kb(pid: int, key: str) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1])
    raise KeyError(key)


def test_a_slow_disk_fills_the_queue_to_its_limit_then_drops(spawn, probe, tmp_path, ros_env):
    for camera in CAMERAS:  # two raw 640x480 cameras at 30 fps: 55 MB/s
        spawn([str(BIN / "signal_generator_node"), "--ros-args", "-r",
               f"__ns:=/cameras/{camera}", "-p", "audio_topic:=''"], name=f"camera_{camera}")
    out = tmp_path / "bags"
    env = dict(ros_env, SLOW_DISK_DIR=str(out), SLOW_DISK_MBPS="20",
               PYTHONPATH=os.pathsep.join(filter(None, [str(SLOW_DISK),
                                                        ros_env.get("PYTHONPATH")])))
    topics = ", ".join(f"/cameras/{c}/image_raw" for c in CAMERAS)
    recorder = spawn([str(BIN / "recorder_node"), "--ros-args", "-p", f"output_dir:={out}",
                      "-p", f"topics:=[{topics}]", "-p", "compression:=none"],
                     name="recorder", env=env)
    wait_for(lambda: recorder.output().count("subscribed to") == 2, 30, "subscriptions",
             on_fail=recorder.output)
    start = probe.call(StartEpisode, "/recorder/start_episode", StartEpisode.Request(task="t"))
    assert start.accepted, start.message
    folder = Path(start.message)
    # 55 MB/s in, 20 MB/s out: the 320 MB queue is full after about 9 s.
    wait_for(lambda: "disk too slow" in recorder.output(), 40, "the queue at its limit",
             on_fail=recorder.output)
    time.sleep(4.0)  # dropping, at the limit
    peak_mb = status_kb(recorder.popen.pid, "VmHWM") / 1024
    stop = probe.call(StopEpisode, "/recorder/stop_episode", StopEpisode.Request(success=True),
                      timeout=60.0)  # the queue drains at 20 MB/s first
    assert stop.accepted, stop.message
    assert 300 < peak_mb < LIMIT_MB, f"recorder peak RSS {peak_mb:.0f} MB"
    meta = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    dropped = int(meta["custom_data"]["audio_vla.dropped_messages"])
    assert dropped > 0
    with AnyReader([folder], default_typestore=types.typestore()) as reader:
        read = sum(1 for _ in reader.messages())
    print(f"peak RSS {peak_mb:.0f} MB; {read} messages kept, {dropped} dropped")
    assert read == meta["message_count"] > 300  # everything queued reached the disk
    assert "Traceback" not in recorder.output()
