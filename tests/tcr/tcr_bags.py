"""Episode bags in the layout the recorder writes (see audio_vla_core.tcr.bags): rosbag2 MCAP
folders with episode metadata in custom_data and TcrScore messages serialized by rclpy."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from rclpy.serialization import serialize_message
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from audio_vla_msgs.msg import TcrScore

SCORE_MSG = Path(sys.prefix) / "share" / "audio_vla_msgs" / "msg" / "TcrScore.msg"


def writer_typestore():
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_msg(SCORE_MSG.read_text(), "audio_vla_msgs/msg/TcrScore"))
    return store


START_S = 1_800_000_000  # when the test bags start recording (s since the epoch)


def score(episode_id: str, task: str, tcr: float, success: bool, target: float = 5.0,
          stamp_s: int = START_S + 10) -> TcrScore:
    msg = TcrScore(task=task, episode_id=episode_id, progress=tcr * target, target=target,
                   tcr=tcr, success=success)
    msg.header.stamp.sec = stamp_s
    return msg


def write_bag(
    path: Path,
    scores: Sequence[object],
    custom: dict[str, str],
    topic: str = "/tcr/score",
    msgtype: str = "audio_vla_msgs/msg/TcrScore",
) -> Path:
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        for key, value in custom.items():
            writer.set_custom_data(key, value)
        connection = writer.add_connection(topic, msgtype, typestore=writer_typestore())
        for i, msg in enumerate(scores):
            writer.write(connection, START_S * 10**9 + i * 10**6, serialize_message(msg))
    return path


def episode_bag(
    folder: Path, name: str, method: str, condition: str, task: str, tcr: float, success: bool,
    **custom: str,
) -> Path:
    """A bag with one episode's final score and its metadata."""
    episode_id = f"ep-{name}"
    metadata = {"audio_vla.episode_id": episode_id, "audio_vla.method": method,
                "audio_vla.condition": condition, "audio_vla.task": task, **custom}
    return write_bag(folder / name, [score(episode_id, task, tcr, success)], metadata)
