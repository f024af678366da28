"""EpisodeWriter and recover on their own: layout, refusal to overwrite, a full disk."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from datetime import datetime
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from rclpy.qos import QoSProfile
from rosbags.highlevel import AnyReader

from audio_vla_core.errors import ConfigError
from audio_vla_core.recording import types
from audio_vla_core.recording.episodes import episode_folder
from audio_vla_core.recording.errors import RecordingError
from audio_vla_core.recording.inspect import check
from audio_vla_core.recording.metadata import qos_dicts
from audio_vla_core.recording.recover import recover
from audio_vla_core.recording.writer import EpisodeWriter, WriterOptions
from audio_vla_core.replay import player
from audio_vla_msgs.srv import StartEpisode, StopEpisode
from support.processes import wait_for

QOS = qos_dicts([QoSProfile(depth=10)])


def cdr_string(text: str) -> bytes:
    return types.typestore().serialize_cdr(
        types.typestore().types["std_msgs/msg/String"](data=text), "std_msgs/msg/String"
    )


def test_layout_and_metadata(tmp_path):
    folder = episode_folder(tmp_path, "EAWM", datetime(2026, 12, 13, 9, 30, 5))
    assert folder == tmp_path / "EAWM" / "2026-12-13" / "EAWM_20261213-093005"
    with EpisodeWriter(folder, {"audio_vla.task": "EAWM"}) as writer:
        writer.add_topic("/chatter", "std_msgs/msg/String", QOS)
        for i in range(5):
            writer.write("/chatter", 1_000_000_000 + i * 10_000_000, cdr_string(f"m{i}"))
    meta = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["relative_file_paths"] == ["EAWM_20261213-093005_0.mcap"]
    assert meta["duration"] == {"nanoseconds": 40_000_000}
    assert meta["topics_with_message_count"][0]["message_count"] == 5
    assert meta["topics_with_message_count"][0]["topic_metadata"][
        "type_description_hash"
    ].startswith("RIHS01_")
    with AnyReader([folder], default_typestore=types.typestore()) as reader:
        assert [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages()] == [
            f"m{i}" for i in range(5)
        ]
    assert (
        episode_folder(tmp_path, "EAWM", datetime(2026, 12, 13, 9, 30, 5)).name
        == "EAWM_20261213-093005_2"
    )


@pytest.mark.parametrize("crcs", [True, False])
def test_chunk_crcs_are_optional(tmp_path, crcs):
    folder = tmp_path / "ep"
    with EpisodeWriter(folder, {}, WriterOptions(chunk_size=64, chunk_crcs=crcs)) as writer:
        writer.add_topic("/chatter", "std_msgs/msg/String", QOS)
        for i in range(20):
            writer.write("/chatter", 1_000 + i, cdr_string(f"m{i}" * 20))
    with (folder / "ep_0.mcap").open("rb") as f:
        chunks = [r for r in StreamReader(f, emit_chunks=True).records if isinstance(r, Chunk)]
    assert len(chunks) > 1 and all((c.uncompressed_crc != 0) == crcs for c in chunks)
    with (folder / "ep_0.mcap").open("rb") as f:  # read back, checking the CRCs there are
        messages = list(make_reader(f, validate_crcs=True).iter_messages())
    assert len(messages) == 20


def test_an_existing_episode_is_never_overwritten(tmp_path):
    folder = tmp_path / "ep"
    folder.mkdir()
    with pytest.raises(RecordingError, match="already exists; refusing to overwrite"):
        EpisodeWriter(folder, {}).open()


@pytest.mark.parametrize("task", ["", "../x", "a b", "-x"])
def test_task_names_are_folder_safe(tmp_path, task):
    with pytest.raises(ConfigError, match="must be letters, digits"):
        episode_folder(tmp_path, task, datetime.now())


def test_options_are_checked():
    with pytest.raises(ValueError, match="compression must be one of zstd, lz4, none"):
        WriterOptions(compression="gzip")


def test_flushed_chunks_survive_a_killed_writer(tmp_path):
    """Flushes bound the loss: after 2.5 s of writing, killed, at least 1.5 s is recoverable."""
    folder = tmp_path / "killed"
    code = f"""
import pathlib, time
from rclpy.qos import QoSProfile
from audio_vla_core.recording import types
from audio_vla_core.recording.metadata import qos_dicts
from audio_vla_core.recording.writer import EpisodeWriter, WriterOptions
store = types.typestore()
String = store.types["std_msgs/msg/String"]
options = WriterOptions(flush_period_s=0.5)
w = EpisodeWriter(pathlib.Path({str(folder)!r}), {{"audio_vla.task": "t"}}, options)
w.open()
w.add_topic("/c", "std_msgs/msg/String", qos_dicts([QoSProfile(depth=10)]))
i = 0
while True:
    w.write("/c", time.time_ns(), store.serialize_cdr(String(data=str(i)), "std_msgs/msg/String"))
    i += 1
    time.sleep(0.01)
"""
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=Path(__file__).parents[2])
    time.sleep(3.0)
    proc.kill()
    proc.wait()
    result = recover(folder)
    assert not result.complete and result.messages >= 100


def write_split_episode(folder: Path) -> int:
    """3.5 s of log time at 100 Hz in 1 s files; a second topic appears in the third file."""
    options = WriterOptions(split_duration_s=1.0, flush_period_s=0.1)
    count = 0
    with EpisodeWriter(folder, {"audio_vla.task": "EAWM"}, options) as writer:
        writer.add_topic("/a", "std_msgs/msg/String", QOS)
        for i in range(350):
            t = 10**9 + i * 10_000_000
            if i == 250:
                writer.add_topic("/b", "std_msgs/msg/String", QOS)
            writer.write("/a", t, cdr_string(f"a{i}"))
            count += 1
            if i >= 250:
                writer.write("/b", t, cdr_string(f"b{i}"))
                count += 1
    return count


def test_a_long_episode_is_split_into_indexed_files(tmp_path):
    folder = tmp_path / "ep"
    total = write_split_episode(folder)
    meta = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    names = [f"ep_{n}.mcap" for n in range(4)]
    assert meta["relative_file_paths"] == names
    assert [f["message_count"] for f in meta["files"]] == [100, 100, 150, 100]
    assert meta["files"][1]["starting_time"] == {"nanoseconds_since_epoch": 2 * 10**9}
    assert meta["files"][1]["duration"] == {"nanoseconds": 990_000_000}
    assert meta["message_count"] == total == 450
    for name in names:  # every file is finished: summary, chunk index, every topic so far
        with (folder / name).open("rb") as f:
            summary = make_reader(f).get_summary()
        assert summary.chunk_indexes and summary.statistics.message_count > 0
        topics = sorted(c.topic for c in summary.channels.values())
        assert topics == (["/a", "/b"] if name >= "ep_2" else ["/a"])
    with AnyReader([folder], default_typestore=types.typestore()) as reader:
        texts = [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages()]
    assert len(texts) == total and texts[:3] == ["a0", "a1", "a2"] and texts[-1] == "b349"
    # replay takes the files in order, and every topic once
    assert sorted(t.name for t in player.topics(folder)) == ["/a", "/b"]
    times = [m.log_time_ns for m in player.messages(folder)]
    assert len(times) == total and times == sorted(times)
    assert check(folder).topics["/a"].count == 350


def test_a_split_bag_whose_recorder_died_recovers_its_last_file_only(tmp_path):
    folder = tmp_path / "ep"
    write_split_episode(folder)
    (folder / "metadata.yaml").unlink()  # killed: no metadata.yaml, the last file unfinished
    last = folder / "ep_3.mcap"
    data = last.read_bytes()
    last.write_bytes(data[: len(data) * 2 // 3])
    before = {n: (folder / n).read_bytes() for n in ("ep_0.mcap", "ep_1.mcap", "ep_2.mcap")}
    result = recover(folder)
    assert not result.complete and result.rewritten == ("ep_3.mcap",)
    assert all((folder / n).read_bytes() == b for n, b in before.items())
    assert (folder / "ep_3.mcap.orig").read_bytes() == data[: len(data) * 2 // 3]
    meta = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["relative_file_paths"] == [f"ep_{n}.mcap" for n in range(4)]
    assert meta["custom_data"]["audio_vla.recovered"] == "true"
    assert meta["custom_data"]["audio_vla.task"] == "EAWM"
    assert 350 < result.messages <= 450  # all of the finished files, some of the last
    with AnyReader([folder], default_typestore=types.typestore()) as reader:
        assert sum(1 for _ in reader.messages()) == result.messages
    again = recover(folder)  # now every file has its index
    assert again.complete and again.messages == result.messages and not again.rewritten


@pytest.fixture
def small_disk(tmp_path):
    if os.geteuid() != 0:
        pytest.skip("mounting a small tmpfs needs root")
    mount = tmp_path / "small"
    mount.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=3m", "tmpfs", str(mount)], check=True)
    yield mount
    subprocess.run(["umount", "-l", str(mount)], check=False)


def test_full_disk_stops_the_episode_and_keeps_the_data(spawn, probe, small_disk):
    bin_dir = Path(sys.executable).parent
    spawn([str(bin_dir / "signal_generator_node")], name="generator")
    recorder = spawn(
        [
            str(bin_dir / "recorder_node"),
            "--ros-args",
            "-p",
            f"output_dir:={small_disk}",
            "-p",
            "topics:=[/image_raw]",
            "-p",
            "compression:=none",
            "-p",
            "min_free_gb:=0.0",
            "-p",
            "flush_period:=0.1",
            "-p",
            "chunk_size:=100000",
        ],
        name="recorder",
    )
    wait_for(lambda: "subscribed to /image_raw" in recorder.output(), 20, "subscription")
    response = probe.call(
        StartEpisode, "/recorder/start_episode", StartEpisode.Request(task="fill")
    )
    assert response.accepted, response.message
    wait_for(
        lambda: "disk full writing" in recorder.output(),
        20,
        "the disk to fill",
        on_fail=recorder.output,
    )
    wait_for(lambda: "stopping episode" in recorder.output(), 5, "the episode to stop")
    assert recorder.poll() is None, "the recorder must survive a full disk"
    stop = probe.call(StopEpisode, "/recorder/stop_episode", StopEpisode.Request(success=True))
    assert not stop.accepted  # already stopped by the full disk
    folder = Path(response.message)
    mcap = folder / f"{folder.name}_0.mcap"  # 3 MB fill in far less than a split's 300 s
    kept = mcap.stat().st_size
    assert kept > 1_000_000
    # Once there is room again the bag is made whole, with every complete chunk.
    for other in small_disk.rglob("*.orig"):
        other.unlink()
    copy = small_disk.parent / "copy"
    subprocess.run(["cp", "-r", str(folder), str(copy)], check=True)
    result = recover(copy)
    assert result.messages >= 1
    assert "Traceback" not in recorder.output()
