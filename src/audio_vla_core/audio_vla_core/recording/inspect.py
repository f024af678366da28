"""What a bag holds (`info`, from metadata.yaml) and whether it is sound (`check`, reading every
message): damaged chunks, rates, gaps, audio `first_frame` jumps, camera drops,
leader/follower coverage."""

from __future__ import annotations

import struct
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from mcap.records import Message

from audio_vla_core.recording import types
from audio_vla_core.recording.chunks import ChunkReport, FileWalk, walk_chunks
from audio_vla_core.recording.errors import BagError
from audio_vla_core.recording.files import bag_files
from audio_vla_core.recording.metadata import METADATA_FILE

AUDIO_TYPE = "audio_vla_msgs/msg/AudioChunk"
IMAGE_TYPES = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage")
FOLLOWER = "/piper/joint_states"
LEADER = "/teleop/leader_joint_states"
STEP_NS = 40_000_000  # one 25 Hz control step
_STAMP = struct.Struct("<iI")  # std_msgs/Header.stamp right after the 4-byte CDR header


def read_metadata(folder: Path) -> dict:
    """``rosbag2_bagfile_information`` of ``folder``'s metadata.yaml, with the fields the
    tools use checked for type (a damaged or hand-edited file is one BagError)."""
    path = folder / METADATA_FILE
    if not path.is_file():
        raise BagError(
            f"{folder} has no {METADATA_FILE}; if its recorder died, run "
            f"`audio-vla bag recover {folder}`"
        )
    try:
        if path.stat().st_size > _METADATA_LIMIT:
            raise BagError(f"{path} is {path.stat().st_size} bytes: not rosbag2 metadata")
        doc = yaml.safe_load(path.read_bytes().decode("utf-8"))
    except UnicodeDecodeError as e:
        raise BagError(f"{path} is not UTF-8 text (byte {e.start})") from None
    except (yaml.YAMLError, RecursionError) as e:
        raise BagError(f"{path} is not YAML: {str(e).splitlines()[0]}") from None
    except OSError as e:
        raise BagError(f"cannot read {path}: {e.strerror or e}") from None
    return metadata_fields(doc, path)


def metadata_fields(doc: object, path: Path) -> dict:
    """The checked ``rosbag2_bagfile_information`` mapping of a parsed metadata document."""
    def need(value: object, kind: type, key: str) -> object:
        if not isinstance(value, kind) or isinstance(value, bool) and kind is not bool:
            raise BagError(f"{path}: {key} must be {_KINDS[kind]}, got {type(value).__name__}")
        if kind is int and not 0 <= value < 2**63:
            raise BagError(f"{path}: {key} must be in 0..2**63-1, got {value}")
        return value

    info = need(doc, dict, "the document")
    meta = need(info.get("rosbag2_bagfile_information"), dict, "rosbag2_bagfile_information")
    for key, field_name in (("duration", "nanoseconds"),
                            ("starting_time", "nanoseconds_since_epoch")):
        section = need(meta.get(key), dict, key)
        need(section.get(field_name), int, f"{key}.{field_name}")
    need(meta.get("message_count"), int, "message_count")
    need(meta.get("storage_identifier"), str, "storage_identifier")
    topics = need(meta.get("topics_with_message_count"), list, "topics_with_message_count")
    for n, entry in enumerate(topics):
        where = f"topics_with_message_count[{n}]"
        topic = need(need(entry, dict, where).get("topic_metadata"), dict,
                     f"{where}.topic_metadata")
        for key in ("name", "type"):
            need(topic.get(key), str, f"{where}.topic_metadata.{key}")
        need(entry.get("message_count"), int, f"{where}.message_count")
    custom = meta.get("custom_data")
    for key, value in need(custom if custom is not None else {}, dict, "custom_data").items():
        if not isinstance(key, str | int | float) or not isinstance(value, str | int | float):
            raise BagError(f"{path}: custom_data entries must be text, got "
                           f"{type(key).__name__}: {type(value).__name__}")
    return meta


_METADATA_LIMIT = 16 * 2**20
_KINDS: dict[type, str] = {dict: "a mapping", int: "an integer", str: "text", list: "a list"}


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
    damage: list[str] = field(default_factory=list)  # damaged chunks and file damage

    @property
    def problems(self) -> list[str]:
        found = list(self.damage)
        found += [f"{t.name}: {p}" for t in self.topics.values() for p in t.problems]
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


def damage_lines(walk: FileWalk, start_ns: int) -> list[str]:
    """One line per damaged chunk of ``walk`` (its span in seconds from ``start_ns`` and what
    it held), then the damage outside its chunks."""
    lines = []
    for c in walk.damaged:
        span = (f"{(c.start_ns - start_ns) / 1e9:.2f}-{(c.end_ns - start_ns) / 1e9:.2f} s"
                if c.end_ns else "time unknown")
        held = f"{c.messages} messages" if c.messages is not None else "messages uncounted"
        lines.append(f"{walk.path.name}: chunk {c.number} at byte {c.offset} ({span}, "
                     f"{held}) is damaged: {c.damage}")
    return lines + [f"{walk.path.name} {p}" for p in walk.problems]


class _Messages:
    """What ``check`` keeps of each message: log times, image stamps, audio frame counters."""

    def __init__(self, store) -> None:
        self.store = store
        self.times: dict[str, list[int]] = {}
        self.stamps: dict[str, list[int]] = {}
        self.firsts: dict[str, list[tuple[int, int, int]]] = {}
        self.undecodable: dict[str, int] = {}

    def add(self, topic: str, type_name: str, log_time: int, raw: bytes) -> None:
        self.times.setdefault(topic, []).append(log_time)
        try:
            if type_name in IMAGE_TYPES:
                self.stamps.setdefault(topic, []).append(_stamp_ns(raw))
            elif type_name == AUDIO_TYPE:
                msg = self.store.deserialize_cdr(raw, type_name)
                self.firsts.setdefault(topic, []).append(
                    (log_time, int(msg.first_frame), int(msg.frames)))
        except Exception:  # a payload the writer never wrote: counted, the rest is read
            self.undecodable[topic] = self.undecodable.get(topic, 0) + 1


def check(folder: Path) -> BagCheck:
    """Read every message of ``folder`` and report gaps, drops and damaged chunks (whose
    messages are skipped; every intact chunk is still read)."""
    meta = read_metadata(folder)
    start = meta["starting_time"]["nanoseconds_since_epoch"]
    duration = meta["duration"]["nanoseconds"]
    topics: dict[str, TopicCheck] = {}
    for entry in meta["topics_with_message_count"]:
        topic = entry["topic_metadata"]
        topics[topic["name"]] = TopicCheck(topic["name"], topic["type"])
    messages = _Messages(types.typestore())
    damage: list[str] = []
    for path in bag_files(folder):
        walk = FileWalk(path)
        try:
            for chunk in walk_chunks(walk):
                _read_chunk(chunk, walk, topics, messages)
        except OSError as e:
            raise BagError(f"cannot read {path}: {e.strerror or e}") from None
        damage += damage_lines(walk, start)
    for name, count in messages.undecodable.items():
        topics[name].problems.append(f"{count} message(s) do not deserialize")
    _report(topics, messages)
    coverage = _coverage(topics, messages.times, start, start + duration)
    return BagCheck(folder, duration / 1e9, topics, coverage, damage)


def _read_chunk(chunk: ChunkReport, walk: FileWalk, topics: dict[str, TopicCheck],
                messages: _Messages) -> None:
    for record in chunk.records:
        if not isinstance(record, Message):
            continue
        channel = walk.channels.get(record.channel_id)
        if channel is None:
            messages.undecodable["(unknown channel)"] = \
                messages.undecodable.get("(unknown channel)", 0) + 1
            topics.setdefault("(unknown channel)", TopicCheck("(unknown channel)", ""))
            continue
        if channel.topic not in topics:
            schema = walk.schemas.get(channel.schema_id)
            topics[channel.topic] = TopicCheck(channel.topic, schema.name if schema else "")
        messages.add(channel.topic, topics[channel.topic].type, record.log_time, record.data)


def _report(topics: dict[str, TopicCheck], messages: _Messages) -> None:
    for name in topics.keys() - messages.times.keys():
        topics[name].problems.append("no messages recorded")
    for name, t in messages.times.items():
        report = topics[name]
        t_arr = np.sort(np.asarray(t))
        report.count = len(t)
        if len(t) > 1 and t_arr[-1] > t_arr[0]:
            report.rate_hz = (len(t) - 1) / ((t_arr[-1] - t_arr[0]) / 1e9)
            report.max_gap_s = float(np.diff(t_arr).max() / 1e9)
    for name, rows in messages.firsts.items():
        pairs = [(first, frames) for _, first, frames in sorted(rows)]
        jumps = [
            (b[0] - a[0] - a[1])
            for a, b in zip(pairs, pairs[1:], strict=False)
            if b[0] != a[0] + a[1]
        ]
        if jumps:
            topics[name].problems.append(
                f"{len(jumps)} audio gap(s), {sum(jumps)} frames missing (first_frame jumps)"
            )
    for name, s in messages.stamps.items():
        if len(s) > 2:
            steps = np.diff(np.sort(np.asarray(s, dtype=np.int64)))
            period = np.median(steps)
            gaps = steps[steps > 1.5 * period]
            if len(gaps) and period > 0:
                dropped = int(np.sum(np.round(gaps / period) - 1))
                topics[name].problems.append(
                    f"about {dropped} frame(s) dropped in {len(gaps)} gap(s)"
                )
