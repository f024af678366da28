"""One pass over an episode bag -> the tables a sample is built from (no image decoding).

The scan keeps, per topic, every message's header stamp and locator; joint states are decoded
(they are small) into position tables; audio chunks keep their frame index and length. From
these the episode's 25 Hz step grid and, per step, the camera frame, audio chunk, proprio and
action rows are fixed once, so reading a sample later touches only the chunks it needs.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from audio_vla_core.data.alignment import latest_at_or_before, step_count
from audio_vla_core.data.bagfile import BagFile, Locator
from audio_vla_core.data.errors import DatasetError
from audio_vla_core.data.spec import NS, DatasetSpec
from audio_vla_core.recording import types
from audio_vla_core.recording.errors import BagError
from audio_vla_core.recording.files import bag_files
from audio_vla_core.recording.inspect import read_metadata

IMAGE_TYPE = "sensor_msgs/msg/Image"
AUDIO_TYPE = "audio_vla_msgs/msg/AudioChunk"
JOINT_TYPE = "sensor_msgs/msg/JointState"
_STAMP = {1: struct.Struct("<iI"), 0: struct.Struct(">iI")}  # by the CDR endianness byte


def header_stamp_ns(raw: bytes | memoryview) -> int:
    """``header.stamp`` of a serialized stamped message, read without deserialising it."""
    sec, nsec = _STAMP[raw[1] & 1].unpack_from(raw, 4)
    return sec * NS + nsec


@dataclass(frozen=True)
class Stream:
    """One topic's messages in stamp order: stamps (ns) and (chunk, offset) locators."""

    stamps: np.ndarray
    locators: np.ndarray  # int64 [N, 2]

    def locator(self, i: int) -> Locator:
        chunk, offset = self.locators[i]
        return Locator(int(chunk), int(offset))


@dataclass(frozen=True)
class AudioStream(Stream):
    first_frames: np.ndarray
    frames: np.ndarray


@dataclass(frozen=True)
class EpisodeIndex:
    """An episode's step grid and, per step, where each input comes from.

    ``frame_rows[camera][k]``, ``audio_rows[k]``: the newest camera frame / audio chunk stamped
    at or before step k; ``proprio[k]``, ``actions[k]``: follower and leader joint positions at
    step k (an action chunk is rows k..k+K-1 of ``actions``).
    """

    folder: Path
    files: tuple[Path, ...]  # the bag's MCAP files, in order
    episode_id: str
    task: str
    instruction: str
    success: bool | None
    start_ns: int
    step_ns: int
    cameras: dict[str, Stream]
    audio: AudioStream
    frame_rows: dict[str, np.ndarray]
    audio_rows: np.ndarray
    proprio: np.ndarray  # float32 [steps, D]
    actions: np.ndarray  # float32 [steps, D]
    damaged_chunks: tuple[str, ...] = ()  # left out of the scan, one line each

    @property
    def steps(self) -> int:
        return len(self.proprio)

    def step_time(self, step: int) -> int:
        return self.start_ns + step * self.step_ns


class _Collector:
    """Per-topic lists filled during the scan, checked and sorted by stamp at the end."""

    def __init__(self, bag: BagFile, spec: DatasetSpec) -> None:
        self.bag = bag
        self.spec = spec
        self.store = types.typestore()
        self.wanted = {spec.topic_of(c): IMAGE_TYPE for c in spec.cameras}
        self.wanted[spec.audio_topic] = AUDIO_TYPE
        self.wanted[spec.proprio_topic] = JOINT_TYPE
        self.wanted[spec.action_topic] = JOINT_TYPE
        self.rows: dict[str, list[tuple]] = {topic: [] for topic in self.wanted}
        self._joint_order: dict[str, tuple[tuple[str, ...], list[int]]] = {}

    def check_types(self) -> None:
        missing = [t for t in self.wanted if t not in self.bag.types]
        if missing:
            raise DatasetError(f"{self.bag.folder} has no {', '.join(missing)} "
                               f"(a training episode needs cameras, audio, proprio and leader)")
        for topic, expected in self.wanted.items():
            if self.bag.types[topic] != expected:
                raise DatasetError(f"{self.bag.folder}: {topic} is "
                                   f"{self.bag.types[topic]}, expected {expected}")

    def add(self, topic: str, locator: Locator, data: memoryview) -> None:
        kind = self.wanted.get(topic)
        if kind == IMAGE_TYPE:
            self.rows[topic].append((header_stamp_ns(data), *locator))
        elif kind == AUDIO_TYPE:
            msg = self.store.deserialize_cdr(data, AUDIO_TYPE)
            self._check_audio(msg)
            self.rows[topic].append((header_stamp_ns(data), *locator, msg.first_frame,
                                     msg.frames))
        elif kind == JOINT_TYPE:
            msg = self.store.deserialize_cdr(data, JOINT_TYPE)
            positions = self._positions(topic, msg)
            # A joint not known yet is NaN (the driver's leader gripper before its first
            # target): such a state is incomplete and counts as not there.
            if np.isfinite(positions).all():
                self.rows[topic].append((header_stamp_ns(data), positions))

    def _check_audio(self, msg: Any) -> None:
        spec = self.spec
        if msg.sample_rate != spec.sample_rate or msg.channels != spec.audio_channels:
            raise DatasetError(
                f"{self.bag.folder}: audio is {msg.sample_rate} Hz x {msg.channels} ch, "
                f"the dataset expects {spec.sample_rate} Hz x {spec.audio_channels} ch")
        if len(msg.data) != msg.frames * msg.channels:
            raise DatasetError(f"{self.bag.folder}: an audio chunk holds {len(msg.data)} "
                               f"samples for {msg.frames} frames x {msg.channels} channels")

    def _positions(self, topic: str, msg: Any) -> np.ndarray:
        names = tuple(msg.name)
        known = self._joint_order.get(topic)
        if known is None or known[0] != names:
            missing = [j for j in self.spec.joint_names if j not in names]
            if missing:
                raise DatasetError(f"{self.bag.folder}: {topic} lacks joint(s) "
                                   f"{', '.join(missing)} (has {', '.join(names) or 'none'})")
            known = (names, [names.index(j) for j in self.spec.joint_names])
            self._joint_order[topic] = known
        return np.asarray(msg.position, dtype=np.float64)[known[1]]

    def stream(self, topic: str) -> Stream:
        rows = self._sorted(topic)
        return Stream(np.array([r[0] for r in rows], np.int64),
                      np.array([r[1:3] for r in rows], np.int64).reshape(-1, 2))

    def audio_stream(self) -> AudioStream:
        rows = self._sorted(self.spec.audio_topic)
        column = [np.array([r[i] for r in rows], np.int64) for i in range(5)]
        return AudioStream(column[0], np.stack(column[1:3], axis=1), column[3], column[4])

    def joints(self, topic: str) -> tuple[np.ndarray, np.ndarray]:
        rows = self._sorted(topic)
        return (np.array([r[0] for r in rows], np.int64),
                np.stack([r[1] for r in rows]).astype(np.float32))

    def _sorted(self, topic: str) -> list[tuple]:
        rows = self.rows[topic]
        if not rows:
            raise DatasetError(f"{self.bag.folder}: {topic} has no messages")
        return sorted(rows, key=lambda r: r[0])


def _episode_keys(folder: Path) -> dict[str, str]:
    try:
        meta = read_metadata(folder)
    except BagError as e:
        raise DatasetError(str(e)) from None
    return {str(k): str(v) for k, v in (meta.get("custom_data") or {}).items()}


def episode_files(folder: Path) -> tuple[Path, ...]:
    try:
        return tuple(bag_files(folder))
    except BagError as e:
        raise DatasetError(str(e)) from None


def build_index(folder: Path, spec: DatasetSpec) -> EpisodeIndex:
    """Scan the bag in ``folder`` once and fix its step grid (see :class:`EpisodeIndex`)."""
    keys = _episode_keys(folder)
    instruction = keys.get("audio_vla.instruction", "").strip()
    if not instruction:
        raise DatasetError(f"{folder}: metadata.yaml has no audio_vla.instruction")
    files = episode_files(folder)
    with BagFile(files) as bag:
        collect = _Collector(bag, spec)
        collect.check_types()
        for message in bag.scan():
            collect.add(message.topic, message.locator, message.data)
        damaged = tuple(bag.damaged)
    cameras = {c: collect.stream(spec.topic_of(c)) for c in spec.cameras}
    audio = collect.audio_stream()
    proprio_t, proprio = collect.joints(spec.proprio_topic)
    leader_t, leader = collect.joints(spec.action_topic)

    audio_end = audio.stamps[-1] + audio.frames[-1] * NS // spec.sample_rate
    firsts = [s.stamps[0] for s in cameras.values()]
    lasts = [s.stamps[-1] for s in cameras.values()]
    start = int(max(*firsts, proprio_t[0], leader_t[0], audio.stamps[0] + spec.audio_window_ns))
    end = int(min(*lasts, proprio_t[-1], leader_t[-1], audio_end))
    steps = step_count(start, end, spec.step_ns)
    if steps == 0:
        raise DatasetError(f"{folder}: cameras, audio, proprio and leader never overlap "
                           f"for a whole step")
    times = start + np.arange(steps, dtype=np.int64) * spec.step_ns
    success = keys.get("audio_vla.success")
    return EpisodeIndex(
        folder=folder,
        files=files,
        episode_id=keys.get("audio_vla.episode_id") or folder.name,
        task=keys.get("audio_vla.task", ""),
        instruction=instruction,
        success=None if success is None else success.lower() == "true",
        start_ns=start,
        step_ns=spec.step_ns,
        cameras=cameras,
        audio=audio,
        frame_rows={c: latest_at_or_before(s.stamps, times) for c, s in cameras.items()},
        audio_rows=latest_at_or_before(audio.stamps, times),
        proprio=proprio[latest_at_or_before(proprio_t, times)],
        actions=leader[latest_at_or_before(leader_t, times)],
        damaged_chunks=damaged,
    )
