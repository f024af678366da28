"""recorder_node end to end: real publishers in other processes, bags read back by rosbags and
by mcap_ros2, a SIGKILLed recorder's bag recovered."""

from __future__ import annotations

import signal
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

from audio_vla_core.recording import types
from audio_vla_core.recording.recover import recover
from audio_vla_core.signals import pattern_image, read_counter
from audio_vla_msgs.srv import StartEpisode, StopEpisode
from support.processes import wait_for
from support.rates import fitted_rate

BIN = Path(sys.executable).parent
IMAGE = "/cameras/third_person/image_raw"
AUDIO = "/contact_mic/audio"
MCAP_MAGIC = b"\x89MCAP0\r\n"


def spawn_generator(spawn):
    return spawn(
        [
            str(BIN / "signal_generator_node"),
            "--ros-args",
            "-r",
            "__ns:=/cameras/third_person",
            "-r",
            f"audio:={AUDIO}",
        ],
        name="generator",
    )


def spawn_recorder(spawn, out: Path, *params: str):
    args = [f"output_dir:={out}", f"topics:=[{IMAGE}, {AUDIO}]", *params]
    return spawn(
        [str(BIN / "recorder_node"), "--ros-args", *(x for a in args for x in ("-p", a))],
        name="recorder",
    )


def start_graph(spawn, out: Path, *params: str):
    generator = spawn_generator(spawn)
    recorder = spawn_recorder(spawn, out, *params)
    wait_for(
        lambda: recorder.output().count("subscribed to") == 2,
        20,
        "recorder subscriptions",
        on_fail=recorder.output,
    )
    return generator, recorder


def start_episode(probe, task="S5GO"):
    request = StartEpisode.Request(
        task=task, instruction="scoop 5 g of oatmeal", operator_name="ada"
    )
    response = probe.call(StartEpisode, "/recorder/start_episode", request)
    assert response.accepted, response.message
    return Path(response.message)


@pytest.mark.parametrize("receive_thread", ["true", "false"], ids=["receiver", "executor"])
def test_episode_bag_reads_back_with_rosbags_and_mcap(spawn, probe, tmp_path, receive_thread):
    _, recorder = start_graph(spawn, tmp_path / "bags", f"receive_thread:={receive_thread}")
    folder = start_episode(probe)
    assert folder.parent.parent.name == "S5GO" and folder.parent.parent.parent == tmp_path / "bags"
    time.sleep(5.0)
    stop = probe.call(
        StopEpisode, "/recorder/stop_episode", StopEpisode.Request(success=True, notes="clean")
    )
    assert stop.accepted and stop.episode_id == folder.name, stop.message

    meta = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "mcap" and meta["version"] == 9
    custom = meta["custom_data"]
    assert custom["audio_vla.task"] == "S5GO" and custom["audio_vla.success"] == "true"
    assert (
        custom["audio_vla.instruction"] == "scoop 5 g of oatmeal"
        and custom["audio_vla.notes"] == "clean"
    )
    assert custom["audio_vla.method"] == "teleop" and custom["audio_vla.condition"] == ""
    # No TCR node in this graph: recorded unscored, and said so.
    assert custom["audio_vla.tcr_note"] == "no TCR node (/tcr/start_episode is not offered)"
    assert "not scored: no TCR node" in recorder.output()

    with AnyReader([folder], default_typestore=types.typestore()) as reader:
        by_topic = {c.topic: c for c in reader.connections}
        assert by_topic[IMAGE].msgtype == "sensor_msgs/msg/Image"
        assert by_topic[AUDIO].msgtype == "audio_vla_msgs/msg/AudioChunk"
        counters, firsts, times = [], [], {IMAGE: [], AUDIO: []}
        for conn, t, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            times[conn.topic].append(t)
            if conn.topic == IMAGE:
                image = np.frombuffer(msg.data, np.uint8).reshape(480, 640, 3)
                counters.append(read_counter(image))
                if len(counters) == 10:
                    np.testing.assert_array_equal(image, pattern_image(counters[-1]))
            else:
                firsts.append(msg.first_frame)
    assert np.all(np.diff(counters) == 1), "images missing from the bag"
    assert np.all(np.diff(firsts) == 1764), "audio chunks missing from the bag"
    for topic, rate in ((IMAGE, 30.0), (AUDIO, 25.0)):
        arrivals = np.array(times[topic]) / 1e9
        assert fitted_rate(arrivals) == pytest.approx(rate, rel=0.05)
        assert arrivals[-1] - arrivals[0] > 4.5

    # An independent reader: mcap with its ROS 2 decoder, through the file's own index.
    with (folder / f"{folder.name}_0.mcap").open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary.statistics.message_count == meta["message_count"]
        decoded = [m for _, _, _, m in reader.iter_decoded_messages(topics=[AUDIO])]
        assert [m.first_frame for m in decoded] == firsts
        assert {s.name for s in summary.schemas.values()} == {
            "sensor_msgs/msg/Image",
            "audio_vla_msgs/msg/AudioChunk",
        }
    assert "episode S5GO_" in recorder.output() and "Traceback" not in recorder.output()


def test_topics_appearing_during_an_episode_are_recorded(spawn, probe, tmp_path):
    recorder = spawn_recorder(spawn, tmp_path / "bags")
    wait_for(lambda: "topics into" in recorder.output(), 20, "recorder up")
    folder = start_episode(probe)
    spawn_generator(spawn)
    wait_for(lambda: recorder.output().count("subscribed to") == 2, 20, "subscriptions")
    time.sleep(2.0)
    stop = probe.call(StopEpisode, "/recorder/stop_episode", StopEpisode.Request(success=True))
    assert stop.accepted, stop.message
    meta = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert "audio_vla.error" not in meta["custom_data"]
    with AnyReader([folder], default_typestore=types.typestore()) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        firsts = [
            reader.deserialize(raw, c.msgtype).first_frame
            for c, _, raw in reader.messages()
            if c.topic == AUDIO
        ]
    assert counts[IMAGE] >= 30 and counts[AUDIO] >= 25, counts
    assert np.all(np.diff(firsts) == 1764)
    assert "Traceback" not in recorder.output()


def test_messages_over_the_queue_limit_are_dropped_and_counted(spawn, probe, tmp_path):
    # A zero limit: while anything waits for the disk, what arrives is dropped.
    _, recorder = start_graph(spawn, tmp_path / "bags", "queue_limit_mb:=0")
    folder = start_episode(probe)
    time.sleep(2.0)
    stop = probe.call(StopEpisode, "/recorder/stop_episode", StopEpisode.Request(success=True))
    assert stop.accepted, stop.message
    meta = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    dropped = int(meta["custom_data"]["audio_vla.dropped_messages"])
    assert dropped > 0 and meta["message_count"] > 0
    assert "disk too slow: 1 messages dropped" in recorder.output()


def test_second_start_is_refused_and_stop_without_episode(spawn, probe, tmp_path):
    start_graph(spawn, tmp_path / "bags")
    start_episode(probe)
    again = probe.call(StartEpisode, "/recorder/start_episode", StartEpisode.Request(task="S5GO"))
    assert not again.accepted and "is still recording" in again.message
    probe.call(StopEpisode, "/recorder/stop_episode", StopEpisode.Request(success=False))
    none = probe.call(StopEpisode, "/recorder/stop_episode", StopEpisode.Request(success=False))
    assert not none.accepted and none.message == "no episode is recording"
    bad = probe.call(StartEpisode, "/recorder/start_episode", StartEpisode.Request(task="../etc"))
    assert not bad.accepted and "must be letters, digits" in bad.message


def test_sigkilled_recorder_leaves_a_recoverable_bag(spawn, probe, tmp_path):
    _, recorder = start_graph(spawn, tmp_path / "bags")
    folder = start_episode(probe)
    time.sleep(4.0)
    recorder.send_signal(signal.SIGKILL)
    recorder.wait(timeout=5)
    assert not (folder / "metadata.yaml").exists()
    data = (folder / f"{folder.name}_0.mcap").read_bytes()
    assert data[-8:] != MCAP_MAGIC, "a killed recorder cannot have written the footer"

    result = recover(folder)
    assert not result.complete
    meta = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["custom_data"]["audio_vla.recovered"] == "true"
    assert meta["custom_data"]["audio_vla.task"] == "S5GO"
    with AnyReader([folder], default_typestore=types.typestore()) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        firsts = [
            reader.deserialize(raw, c.msgtype).first_frame
            for c, _, raw in reader.messages()
            if c.topic == AUDIO
        ]
    # At most one flush period (1 s) of the 4 s is lost.
    assert counts[AUDIO] >= 25 * 2.5 and counts[IMAGE] >= 30 * 2.5
    assert np.all(np.diff(firsts) == 1764)
    assert (folder / f"{folder.name}_0.mcap.orig").exists()
