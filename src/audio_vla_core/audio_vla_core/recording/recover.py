"""Making a bag readable again: a recorder that died, or files that were damaged later.

Every file is walked chunk by chunk (:mod:`.chunks`). A file that is whole (its summary, every
chunk and CRC intact) is kept as it is. Any other file is written anew from its intact chunks'
messages with a fresh index, its original kept beside it as ``*.mcap.orig``; what could not be
kept (damaged chunks, a cut-off tail) is reported. metadata.yaml is written for all files.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.records import Message
from mcap.writer import Writer

from audio_vla_core.recording.chunks import FileWalk, walk_chunks
from audio_vla_core.recording.errors import BagError
from audio_vla_core.recording.files import bag_files
from audio_vla_core.recording.inspect import damage_lines
from audio_vla_core.recording.metadata import BagSummary, FileRecord, TopicRecord
from audio_vla_core.recording.writer import COMPRESSION, EPISODE_RECORD, LIBRARY, START_RECORD


@dataclass(frozen=True)
class RecoveryResult:
    folder: Path
    messages: int
    summary: BagSummary
    rewritten: tuple[str, ...] = ()  # files written anew (originals kept as *.mcap.orig)
    lost: tuple[str, ...] = ()  # one line per damaged chunk or damaged stretch of a file
    lost_chunks: int = 0

    @property
    def complete(self) -> bool:
        """Every file was whole: nothing was rewritten or lost."""
        return not self.rewritten


@dataclass
class _Part:
    """What one file holds: its span and count, topics, metadata records, and its walk."""

    file: FileRecord
    walk: FileWalk
    topics: dict[str, tuple[str, str]] = field(default_factory=dict)  # topic -> (type, qos)
    counts: dict[str, int] = field(default_factory=dict)
    unknown_channel: int = 0  # messages whose channel record was lost with a damaged chunk

    @property
    def metadata(self) -> dict[str, dict[str, str]]:
        return self.walk.metadata


def recover(folder: Path, compression: str = "zstd") -> RecoveryResult:
    files = bag_files(folder)
    folder = files[0].parent
    parts = []
    for path in files:
        part = _survey(path)
        if not part.walk.intact:
            part = _rewrite(path, part, compression)
        parts.append(part)
    topics: dict[str, TopicRecord] = {}
    custom: dict[str, str] = {}
    for part in parts:
        for name, (type_name, qos) in part.topics.items():
            record = topics.setdefault(
                name, TopicRecord(name, type_name, _qos(qos), _hash(type_name)))
            record.count += part.counts.get(name, 0)
        custom.update(part.metadata.get(START_RECORD, {}))
    custom.update(parts[-1].metadata.get(EPISODE_RECORD, {}))
    counted = [p.file for p in parts if p.file.count]
    start = min((f.start_ns for f in counted), default=0)
    rewritten = tuple(p.file.path for p in parts if not p.walk.intact)
    lost = [line for p in parts if not p.walk.intact for line in damage_lines(p.walk, start)]
    lost += [f"{p.file.path}: {p.unknown_channel} messages of channels whose definition was "
             f"lost" for p in parts if p.unknown_channel]
    lost_chunks = sum(len(p.walk.damaged) for p in parts)
    if rewritten:
        custom["audio_vla.recovered"] = "true"
    if lost_chunks:
        custom["audio_vla.lost_chunks"] = str(lost_chunks)
    summary = BagSummary(
        [p.file for p in parts], list(topics.values()),
        start, max((f.end_ns for f in counted), default=0), custom, compression)
    summary.write(folder)
    return RecoveryResult(folder, summary.message_count, summary, rewritten, tuple(lost),
                          lost_chunks)


def _survey(path: Path) -> _Part:
    """Walk ``path`` once: its intact chunks' messages counted, its damage found."""
    part = _Part(FileRecord(path.name), FileWalk(path))
    for chunk in _walk(part.walk):
        for record in chunk.records:
            if isinstance(record, Message):
                _count(part, record)
    return part


def _rewrite(source: Path, surveyed: _Part, compression: str) -> _Part:
    """Write every intact chunk's messages of ``source`` into a new indexed file in its place
    (schemas, channels and metadata records as the survey found them)."""
    found = surveyed.walk
    part = _Part(FileRecord(source.name), FileWalk(source))
    target = source.with_suffix(".mcap.recovering")
    with target.open("wb") as f_out:
        writer = Writer(f_out, compression=COMPRESSION[compression], enable_crcs=True)
        writer.start(profile="ros2", library=LIBRARY)
        schema_ids = {sid: writer.register_schema(s.name, s.encoding, s.data)
                      for sid, s in found.schemas.items()}
        channel_ids = {
            cid: writer.register_channel(c.topic, c.message_encoding, schema_ids[c.schema_id],
                                         c.metadata)
            for cid, c in found.channels.items() if c.schema_id in schema_ids
        }
        for name, values in found.metadata.items():
            writer.add_metadata(name, values)
        for chunk in _walk(part.walk):
            for record in chunk.records:
                if not isinstance(record, Message):
                    continue
                if record.channel_id in channel_ids:
                    writer.add_message(channel_ids[record.channel_id], record.log_time,
                                       record.data, record.publish_time, record.sequence)
                _count(part, record, channels=found)
        writer.finish()
    if not found.schemas and not part.file.count:
        target.unlink()
        raise BagError(f"{source} holds no readable MCAP records")
    source.replace(_free(source.with_suffix(".mcap.orig")))
    target.replace(source)
    part.walk.metadata.update(found.metadata)
    return part


def _walk(walk: FileWalk):
    try:
        yield from walk_chunks(walk)
    except OSError as e:
        raise BagError(f"cannot read {walk.path}: {e.strerror or e}") from None


def _count(part: _Part, message: Message, channels: FileWalk | None = None) -> None:
    known = channels or part.walk
    channel = known.channels.get(message.channel_id)
    if channel is None or channel.schema_id not in known.schemas:
        part.unknown_channel += 1
        return
    part.topics.setdefault(channel.topic, (known.schemas[channel.schema_id].name,
                                           channel.metadata.get("offered_qos_profiles", "[]")))
    part.counts[channel.topic] = part.counts.get(channel.topic, 0) + 1
    part.file.add(message.log_time)


def _free(path: Path) -> Path:
    """``path``, or ``path.N`` for the first N not taken: an earlier original is never lost."""
    candidate, n = path, 1
    while candidate.exists():
        candidate, n = path.with_name(f"{path.name}.{n}"), n + 1
    return candidate


def _qos(text: str) -> list:
    try:
        profiles = yaml.safe_load(text)
    except yaml.YAMLError:
        return []
    return profiles if isinstance(profiles, list) else []


def _hash(type_name: str) -> str:
    from audio_vla_core.recording import types

    try:
        return types.type_hash(type_name)
    except KeyError:
        return ""
