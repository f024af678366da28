"""Synthetic episode bags in the recorder's exact layout, with known stamps and contents.

Every value encodes where it came from, so a test can tell exactly which message landed in
which step: camera frame i of camera c is a uniform image of red = i % 256, green = 40 * c;
audio frame n (counted from capture start) is n * 1e-6 on channel 0 and its negative on
channel 1; joint state j of a track has joint d = track + d / 10 + j / 1e4 (track 0: follower,
1: leader), published in a different joint order than the dataset's.
"""

from __future__ import annotations

from collections.abc import Callable, Collection
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rclpy.qos import QoSProfile

from audio_vla_core.recording import types
from audio_vla_core.recording.metadata import qos_dicts
from audio_vla_core.recording.writer import EpisodeWriter, WriterOptions

T0 = 1_800_000_000_000_000_000
MS = 1_000_000
FRAME_NS = 33_333_333
CHUNK_NS = 40 * MS
JOINT_NS = 5 * MS
BLOCK = 1764
CAMERAS = ("third_person", "wrist")
PUBLISHED_ORDER = ("gripper", "joint1", "joint2", "joint3", "joint4", "joint5", "joint6")
QOS = qos_dicts([QoSProfile(depth=10)])


@dataclass(frozen=True)
class Stream:
    """Stamps ``T0 + offset + i * period`` for i in range(count), except ``skip``; each
    message is logged (received) ``latency`` after its stamp."""

    offset: int
    period: int
    count: int
    latency: int
    skip: Collection[int] = ()

    def stamps(self) -> list[tuple[int, int]]:
        return [(i, T0 + self.offset + i * self.period)
                for i in range(self.count) if i not in self.skip]


def uniform_frame(camera: int, i: int, shape: tuple[int, int]) -> np.ndarray:
    frame = np.empty((*shape, 3), np.uint8)
    frame[...] = (i % 256, 40 * camera, 7)
    return frame


def joint_positions(track: int, j: int) -> np.ndarray:
    """The dataset-order (joint1..joint6, gripper) positions of state j of ``track``."""
    return (track + np.arange(7) / 10 + j / 1e4).astype(np.float64)


def audio_block(k: int) -> np.ndarray:
    """Chunk k as frames x channels."""
    n = np.arange(k * BLOCK, (k + 1) * BLOCK, dtype=np.float64) * 1e-6
    return np.stack([n, -n], axis=1).astype(np.float32)


@dataclass
class EpisodeBag:
    """What to write; the defaults are a sound 2 s episode."""

    instruction: str = "pick up the red cup"
    task: str = "pick"
    episode_id: str | None = None
    cameras: dict[str, Stream] = field(default_factory=lambda: {
        "third_person": Stream(5 * MS, FRAME_NS, 60, 2 * MS),
        "wrist": Stream(12 * MS, FRAME_NS, 60, 2 * MS)})
    audio: Stream = Stream(0, CHUNK_NS, 50, CHUNK_NS + MS)
    proprio: Stream = Stream(1 * MS, JOINT_NS, 400, MS // 2)
    leader: Stream | None = Stream(3 * MS, JOINT_NS, 400, MS // 2)
    unknown_leader_gripper: int = 0  # the first N leader states have a NaN gripper
    image_shape: tuple[int, int] = (24, 32)
    frame: Callable[[int, int, tuple[int, int]], np.ndarray] = uniform_frame
    chunk_bytes: int = 4 * 2**20
    split_s: float = 0.0  # the recorder's split_duration (0: one file)

    def write(self, folder: Path) -> Path:
        store = types.typestore()
        image, chunk, joints = (store.types[t] for t in (
            "sensor_msgs/msg/Image", "audio_vla_msgs/msg/AudioChunk",
            "sensor_msgs/msg/JointState"))
        messages: list[tuple[int, str, bytes]] = []

        def header(t: int):
            return store.types["std_msgs/msg/Header"](
                stamp=store.types["builtin_interfaces/msg/Time"](sec=t // 10**9,
                                                                 nanosec=t % 10**9),
                frame_id="")

        for c, (camera, stream) in enumerate(self.cameras.items()):
            height, width = self.image_shape
            for i, t in stream.stamps():
                msg = image(header=header(t), height=height, width=width, encoding="rgb8",
                            is_bigendian=0, step=width * 3,
                            data=self.frame(c, i, self.image_shape).reshape(-1))
                messages.append((t + stream.latency, f"/cameras/{camera}/image_raw",
                                 store.serialize_cdr(msg, image.__msgtype__)))
        for k, t in self.audio.stamps():
            msg = chunk(header=header(t), sample_rate=44100, channels=2, first_frame=k * BLOCK,
                        frames=BLOCK, data=audio_block(k).reshape(-1))
            messages.append((t + self.audio.latency, "/contact_mic/audio",
                             store.serialize_cdr(msg, chunk.__msgtype__)))
        tracks = [("/piper/joint_states", self.proprio, 0)]
        if self.leader is not None:
            tracks.append(("/teleop/leader_joint_states", self.leader, 1))
        order = [("joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "gripper").index(n)
                 for n in PUBLISHED_ORDER]
        for topic, stream, track in tracks:
            for j, t in stream.stamps():
                position = joint_positions(track, j)
                if track == 1 and j < self.unknown_leader_gripper:
                    position[6] = np.nan
                msg = joints(header=header(t), name=list(PUBLISHED_ORDER),
                             position=position[order],
                             velocity=np.zeros(0), effort=np.zeros(0))
                messages.append((t + stream.latency, topic,
                                 store.serialize_cdr(msg, joints.__msgtype__)))
        episode = {"audio_vla.task": self.task, "audio_vla.instruction": self.instruction,
                   "audio_vla.episode_id": self.episode_id or folder.name,
                   "audio_vla.success": "true"}
        options = WriterOptions(chunk_size=self.chunk_bytes, split_duration_s=self.split_s)
        with EpisodeWriter(folder, episode, options) as w:
            for camera in self.cameras:
                w.add_topic(f"/cameras/{camera}/image_raw", image.__msgtype__, QOS)
            w.add_topic("/contact_mic/audio", chunk.__msgtype__, QOS)
            for topic, _, _ in tracks:
                w.add_topic(topic, joints.__msgtype__, QOS)
            for log_time, topic, data in sorted(messages, key=lambda m: m[0]):
                w.write(topic, log_time, data)
        return folder
