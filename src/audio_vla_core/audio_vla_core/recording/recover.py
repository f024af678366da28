"""Re-indexing a bag whose recorder died: keep every complete chunk, rebuild summary and
metadata.yaml. A split bag's finished files are read through their index and kept as they
are; a file without one (the last, being written when the recorder died) is rewritten from
its complete records, and its original is kept beside it as ``*.mcap.orig``."""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import Writer

from audio_vla_core.recording.errors import BagError
from audio_vla_core.recording.files import bag_files
from audio_vla_core.recording.metadata import BagSummary, FileRecord, TopicRecord
from audio_vla_core.recording.writer import COMPRESSION, EPISODE_RECORD, LIBRARY, START_RECORD


@dataclass(frozen=True)
class RecoveryResult:
    folder: Path
    messages: int
    summary: BagSummary
    rewritten: tuple[str, ...] = ()  # files re-indexed (originals kept as *.mcap.orig)

    @property
    def complete(self) -> bool:
        """Every file already had its index: nothing was lost."""
        return not self.rewritten


@dataclass
class _Part:
    """What one file holds: its span and count, topics, schemas and metadata records."""

    file: FileRecord
    complete: bool
    topics: dict[str, tuple[str, str]] = field(default_factory=dict)  # topic -> (type, qos)
    counts: dict[str, int] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)


def recover(folder: Path, compression: str = "zstd") -> RecoveryResult:
    files = bag_files(folder)
    folder = files[0].parent
    parts = [_indexed(path) or _rewrite(path, compression) for path in files]
    topics: dict[str, TopicRecord] = {}
    custom: dict[str, str] = {}
    for part in parts:
        for name, (type_name, qos) in part.topics.items():
            record = topics.setdefault(
                name, TopicRecord(name, type_name, yaml.safe_load(qos) or [], _hash(type_name)))
            record.count += part.counts.get(name, 0)
        custom.update(part.metadata.get(START_RECORD, {}))
    custom.update(parts[-1].metadata.get(EPISODE_RECORD, {}))
    rewritten = tuple(p.file.path for p in parts if not p.complete)
    if rewritten:
        custom["audio_vla.recovered"] = "true"
    counted = [p.file for p in parts if p.file.count]
    summary = BagSummary(
        [p.file for p in parts], list(topics.values()),
        min((f.start_ns for f in counted), default=0), max((f.end_ns for f in counted), default=0),
        custom, compression)
    summary.write(folder)
    return RecoveryResult(folder, summary.message_count, summary, rewritten)


def _indexed(path: Path) -> _Part | None:
    """A finished file, from its summary (None if it has none: it must be rewritten)."""
    try:
        with path.open("rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            if summary is None or summary.statistics is None:
                return None
            metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    except (McapError, EOFError, ValueError, KeyError, OSError, struct.error):
        return None
    stats = summary.statistics
    part = _Part(FileRecord(path.name, stats.message_start_time, stats.message_end_time,
                            stats.message_count), True, metadata=metadata)
    for cid, channel in summary.channels.items():
        part.topics[channel.topic] = (summary.schemas[channel.schema_id].name,
                                      channel.metadata.get("offered_qos_profiles", "[]"))
        part.counts[channel.topic] = stats.channel_message_counts.get(cid, 0)
    return part


def _rewrite(source: Path, compression: str) -> _Part:
    """Copy every complete record of ``source`` into a new indexed file in its place."""
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    part = _Part(FileRecord(source.name), False)
    target = source.with_suffix(".mcap.recovering")
    with source.open("rb") as f_in, target.open("wb") as f_out:
        writer = Writer(f_out, compression=COMPRESSION[compression])
        writer.start(profile="ros2", library=LIBRARY)
        written_schemas: dict[int, int] = {}
        written_channels: dict[int, int] = {}
        try:
            for record in StreamReader(f_in, emit_chunks=False).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                    written_schemas[record.id] = writer.register_schema(
                        record.name, record.encoding, record.data
                    )
                elif isinstance(record, Channel):
                    channels[record.id] = record
                    written_channels[record.id] = writer.register_channel(
                        record.topic,
                        record.message_encoding,
                        written_schemas[record.schema_id],
                        record.metadata,
                    )
                    part.topics[record.topic] = (
                        schemas[record.schema_id].name,
                        record.metadata.get("offered_qos_profiles", "[]"))
                elif isinstance(record, Message):
                    writer.add_message(
                        written_channels[record.channel_id],
                        record.log_time,
                        record.data,
                        record.publish_time,
                        record.sequence,
                    )
                    topic = channels[record.channel_id].topic
                    part.counts[topic] = part.counts.get(topic, 0) + 1
                    part.file.add(record.log_time)
                elif isinstance(record, Metadata):
                    writer.add_metadata(record.name, record.metadata)
                    part.metadata[record.name] = dict(record.metadata)
        except (McapError, EOFError, ValueError, KeyError, struct.error):
            pass  # the end of the last complete record: everything before it is kept
        writer.finish()
    if not schemas and not part.file.count:
        target.unlink()
        raise BagError(f"{source} holds no readable MCAP records")
    source.replace(source.with_suffix(".mcap.orig"))
    target.replace(source)
    return part


def _hash(type_name: str) -> str:
    from audio_vla_core.recording import types

    try:
        return types.type_hash(type_name)
    except KeyError:
        return ""
