"""Re-indexing a bag whose recorder died: keep every complete chunk, rebuild summary and
metadata.yaml. The original file is kept beside the result as ``*.mcap.orig``."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import Writer

from audio_vla_core.recording.errors import BagError
from audio_vla_core.recording.metadata import BagSummary, TopicRecord
from audio_vla_core.recording.writer import COMPRESSION, EPISODE_RECORD, LIBRARY, START_RECORD


@dataclass(frozen=True)
class RecoveryResult:
    folder: Path
    messages: int
    complete: bool  # the file already had its summary: nothing was lost
    summary: BagSummary


def mcap_file(folder: Path) -> Path:
    if folder.is_file() and folder.suffix == ".mcap":
        return folder
    files = sorted(folder.glob("*.mcap")) if folder.is_dir() else []
    if len(files) != 1:
        raise BagError(f"{folder}: expected one .mcap file in the bag folder, found {len(files)}")
    return files[0]


def recover(folder: Path, compression: str = "zstd") -> RecoveryResult:
    source = mcap_file(folder)
    folder = source.parent
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    metadata: dict[str, dict[str, str]] = {}
    target = source.with_suffix(".mcap.recovering")
    counts: dict[int, int] = {}
    start = end = None
    complete = False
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
                elif isinstance(record, Message):
                    writer.add_message(
                        written_channels[record.channel_id],
                        record.log_time,
                        record.data,
                        record.publish_time,
                        record.sequence,
                    )
                    counts[record.channel_id] = counts.get(record.channel_id, 0) + 1
                    start = record.log_time if start is None else min(start, record.log_time)
                    end = record.log_time if end is None else max(end, record.log_time)
                elif isinstance(record, Metadata):
                    metadata[record.name] = dict(record.metadata)
            complete = True
        except (McapError, EOFError, ValueError, KeyError):
            pass  # the end of the last complete record: everything before it is kept
        custom = {**metadata.get(START_RECORD, {}), **metadata.get(EPISODE_RECORD, {})}
        if not complete:
            custom["audio_vla.recovered"] = "true"
        writer.add_metadata(EPISODE_RECORD, custom)
        writer.finish()
    if not schemas and not counts:
        target.unlink()
        raise BagError(f"{source} holds no readable MCAP records")
    topics = [
        TopicRecord(
            c.topic,
            schemas[c.schema_id].name,
            yaml.safe_load(c.metadata.get("offered_qos_profiles", "[]")) or [],
            _hash(schemas[c.schema_id].name),
            counts.get(cid, 0),
        )
        for cid, c in channels.items()
    ]
    summary = BagSummary(source.name, topics, start or 0, end or 0, custom, compression)
    source.replace(source.with_suffix(".mcap.orig"))
    target.replace(source)
    summary.write(folder)
    return RecoveryResult(folder, summary.message_count, complete, summary)


def _hash(type_name: str) -> str:
    from audio_vla_core.recording import types

    try:
        return types.type_hash(type_name)
    except KeyError:
        return ""
