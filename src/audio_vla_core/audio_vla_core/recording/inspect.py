"""What a bag holds (`info`, from metadata.yaml) and whether it is sound (`check`, reading every
message): rates, gaps, audio `first_frame` jumps, camera drops, leader/follower coverage."""

from __future__ import annotations

import struct
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from rosbags.highlevel import AnyReader, AnyReaderError

from audio_vla_core.recording import types
from audio_vla_core.recording.errors import BagError
from audio_vla_core.recording.metadata import METADATA_FILE

AUDIO_TYPE = "audio_vla_msgs/msg/AudioChunk"
IMAGE_TYPES = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage")
FOLLOWER = "/piper/joint_states"
LEADER = "/teleop/leader_joint_states"
STEP_NS = 40_000_000  # one 25 Hz control step
_STAMP = struct.Struct("<iI")  # std_msgs/Header.stamp right after the 4-byte CDR header


def read_metadata(folder: Path) -> dict:
    path = folder / METADATA_FILE
    if not path.is_file():
        raise BagError(
            f"{folder} has no {METADATA_FILE}; if its recorder died, run "
            f"`audio-vla bag recover {folder}`"
        )
    try:
        return yaml.safe_load(path.read_text())["rosbag2_bagfile_information"]
    except (yaml.YAMLError, KeyError, TypeError) as e:
        raise BagError(f"{path} is not rosbag2 metadata: {e}") from e


@dataclass
class TopicCheck:
    name: str
    type: str
    count: int = 0
    rate_hz: float = 0.0
    max_gap_s: float = 0.0
    problems: list[str] = field(default_factory=list)


@dataclass
class BagCheck:
    folder: Path
    duration_s: float
    topics: dict[str, TopicCheck]
    coverage: float | None  # share of control steps with both leader and follower states

    @property
    def problems(self) -> list[str]:
        found = [f"{t.name}: {p}" for t in self.topics.values() for p in t.problems]
        if self.coverage is not None and self.coverage < 0.95:
            found.append(
                f"leader/follower states cover only {self.coverage:.0%} of the control steps"
            )
        return found


def _stamp_ns(raw: bytes) -> int:
    sec, nsec = _STAMP.unpack_from(raw, 4)
    return sec * 10**9 + nsec


def _coverage(topics: Iterable[str], times: dict[str, list[int]], start: int,
              end: int) -> float | None:
    if FOLLOWER not in topics and LEADER not in topics:
        return None
    steps = max(1, (end - start) // STEP_NS)
    covered = np.ones(steps, bool)
    for topic in (FOLLOWER, LEADER):
        seen = np.zeros(steps, bool)
        if topic in times:
            index = (np.asarray(times[topic]) - start) // STEP_NS
            seen[np.clip(index, 0, steps - 1)] = True
        covered &= seen
    return float(covered.mean())


def check(folder: Path) -> BagCheck:
    """Read every message of ``folder`` and report gaps and drops."""
    meta = read_metadata(folder)
    times: dict[str, list[int]] = {}
    stamps: dict[str, list[int]] = {}
    firsts: dict[str, list[tuple[int, int]]] = {}
    topics: dict[str, TopicCheck] = {}
    try:
        with AnyReader([folder], default_typestore=types.typestore()) as reader:
            for conn in reader.connections:
                topics[conn.topic] = TopicCheck(conn.topic, conn.msgtype)
            for conn, t, raw in reader.messages():
                times.setdefault(conn.topic, []).append(t)
                if conn.msgtype in IMAGE_TYPES:
                    stamps.setdefault(conn.topic, []).append(_stamp_ns(raw))
                elif conn.msgtype == AUDIO_TYPE:
                    msg = reader.deserialize(raw, conn.msgtype)
                    firsts.setdefault(conn.topic, []).append((msg.first_frame, msg.frames))
    except (AnyReaderError, OSError) as e:
        raise BagError(f"cannot read {folder}: {e}") from e
    start = meta["starting_time"]["nanoseconds_since_epoch"]
    duration = meta["duration"]["nanoseconds"]
    for name in topics.keys() - times.keys():
        topics[name].problems.append("no messages recorded")
    for name, t in times.items():
        report = topics[name]
        t_arr = np.asarray(t)
        report.count = len(t)
        if len(t) > 1:
            report.rate_hz = (len(t) - 1) / ((t_arr[-1] - t_arr[0]) / 1e9)
            report.max_gap_s = float(np.diff(t_arr).max() / 1e9)
    for name, pairs in firsts.items():
        jumps = [
            (b[0] - a[0] - a[1])
            for a, b in zip(pairs, pairs[1:], strict=False)
            if b[0] != a[0] + a[1]
        ]
        if jumps:
            topics[name].problems.append(
                f"{len(jumps)} audio gap(s), {sum(jumps)} frames missing (first_frame jumps)"
            )
    for name, s in stamps.items():
        if len(s) > 2:
            period = np.median(np.diff(s))
            gaps = np.diff(s)[np.diff(s) > 1.5 * period]
            if len(gaps):
                dropped = int(np.sum(np.round(gaps / period) - 1))
                topics[name].problems.append(
                    f"about {dropped} frame(s) dropped in {len(gaps)} gap(s)"
                )
    coverage = _coverage(topics, times, start, start + duration)
    return BagCheck(folder, duration / 1e9, topics, coverage)
