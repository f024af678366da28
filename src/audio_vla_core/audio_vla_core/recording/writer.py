"""One episode -> one rosbag2 MCAP bag folder, written from already-serialized messages.

Messages arrive as CDR bytes straight from the subscriptions and are never deserialised. The
open chunk is flushed to the file every ``flush_period_s``, so a recorder killed outright loses
at most that much: everything before it is complete chunks that `recover` can re-index.

The mcap writer keeps every chunk's index entry in memory until it finishes the file (about
0.9 KB per 4 MiB chunk: 0.7 MB a minute at 56 MB/s). So a long episode is split into files of
``split_duration_s`` each (``<name>_0.mcap``, ``<name>_1.mcap``, ... as rosbag2's
``--max-bag-duration`` does), each finished and indexed when the next begins: the writer's
memory stays flat however long the episode, and a crash leaves every earlier file intact.
"""

from __future__ import annotations

import errno
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

import yaml
from mcap.writer import CompressionType, Writer

from audio_vla_core.recording import types
from audio_vla_core.recording.errors import DiskFullError, RecordingError
from audio_vla_core.recording.metadata import BagSummary, FileRecord, TopicRecord

COMPRESSION = {
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
    "none": CompressionType.NONE,
}
LIBRARY = "audio_vla recorder"
START_RECORD = "audio_vla.episode_start"
EPISODE_RECORD = "audio_vla.episode"


@dataclass(frozen=True)
class WriterOptions:
    compression: str = "zstd"
    chunk_size: int = 4 * 2**20
    flush_period_s: float = 1.0
    # CRC32 of each chunk's uncompressed data (and of the data section and the summary), by
    # which readers tell a damaged chunk from an intact one.
    chunk_crcs: bool = True
    split_duration_s: float = 300.0  # a new file after this much log time; 0: one file

    def __post_init__(self) -> None:
        if self.compression not in COMPRESSION:
            raise ValueError(
                f"compression must be one of {', '.join(COMPRESSION)}, got {self.compression!r}"
            )
        if self.chunk_size <= 0 or self.flush_period_s <= 0:
            raise ValueError("chunk_size and flush_period_s must be > 0")
        if self.split_duration_s < 0:
            raise ValueError(f"split_duration must be >= 0 s, got {self.split_duration_s}")


class EpisodeWriter:
    """Context manager writing ``<folder>/<folder name>_N.mcap`` and ``metadata.yaml``.

    Refuses an existing folder: a recorded episode is never overwritten.
    """

    def __init__(
        self, folder: Path, episode: Mapping[str, str], options: WriterOptions = WriterOptions()
    ):
        self.folder = folder
        self.options = options
        self.episode = dict(episode)
        self.files: list[FileRecord] = []
        self._stream: BinaryIO | None = None
        self._writer: Writer | None = None
        self._channels: dict[str, int] = {}  # topic -> channel id in the current file
        self._schemas: dict[str, int] = {}
        self._topics: dict[str, TopicRecord] = {}
        self._start_ns: int | None = None
        self._end_ns = 0
        self._last_flush = 0.0
        self.bytes_written = 0

    @property
    def path(self) -> Path:
        """The file being written."""
        return self.folder / self.files[-1].path

    def __enter__(self) -> EpisodeWriter:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def open(self) -> None:
        try:
            self.folder.mkdir(parents=True, exist_ok=False)
        except FileExistsError as e:
            raise RecordingError(
                f"{self.folder} already exists; refusing to overwrite a recording"
            ) from e
        except OSError as e:
            raise RecordingError(f"cannot create {self.folder}: {e.strerror}") from e
        self._open_file()

    def _open_file(self) -> None:
        """Start the next file: header, the episode, every topic declared so far."""
        self.files.append(FileRecord(f"{self.folder.name}_{len(self.files)}.mcap"))
        self._stream = self.path.open("wb")
        self._writer = writer = Writer(
            self._stream,
            chunk_size=self.options.chunk_size,
            compression=COMPRESSION[self.options.compression],
            enable_crcs=self.options.chunk_crcs,
        )
        self._guard(
            lambda: (
                writer.start(profile="ros2", library=LIBRARY),
                writer.add_metadata(START_RECORD, self.episode),
            )
        )
        self._channels, self._schemas = {}, {}
        for record in self._topics.values():
            self._register(record)
        self._guard(writer.flush)
        self._last_flush = time.monotonic()

    def _split(self) -> None:
        """Finish (index) the current file and go on in the next one."""
        writer, self._writer = self._writer, None
        self._guard(writer.finish)
        self._close_stream()
        self._open_file()

    def _register(self, record: TopicRecord) -> None:
        writer = self._require()
        if record.type not in self._schemas:
            self._schemas[record.type] = writer.register_schema(
                name=record.type, encoding="ros2msg", data=types.definition(record.type).encode()
            )
        self._channels[record.name] = writer.register_channel(
            topic=record.name,
            message_encoding="cdr",
            schema_id=self._schemas[record.type],
            metadata={"offered_qos_profiles": yaml.safe_dump(record.qos, sort_keys=False)},
        )

    def add_topic(self, name: str, type_name: str, qos: list[dict[str, Any]]) -> None:
        """Declare a topic before its first message (schemas and channels are written once
        per file)."""
        if name in self._topics:
            return
        record = TopicRecord(name, type_name, qos, types.type_hash(type_name))
        self._guard(lambda: self._register(record))
        self._topics[name] = record

    def write(
        self, topic: str, log_time_ns: int, data: bytes, publish_time_ns: int | None = None
    ) -> None:
        self._require()
        split_ns = self.options.split_duration_s * 1e9
        current = self.files[-1]
        if split_ns and current.count and log_time_ns - current.start_ns >= split_ns:
            self._split()
            current = self.files[-1]
        writer = self._writer
        record = self._topics[topic]
        self._guard(
            lambda: writer.add_message(
                channel_id=self._channels[topic],
                log_time=log_time_ns,
                data=data,
                publish_time=publish_time_ns or log_time_ns,
                sequence=record.count,
            )
        )
        record.count += 1
        current.add(log_time_ns)
        self.bytes_written += len(data)
        self._start_ns = log_time_ns if self._start_ns is None else min(self._start_ns, log_time_ns)
        self._end_ns = max(self._end_ns, log_time_ns)
        now = time.monotonic()
        if now - self._last_flush >= self.options.flush_period_s:
            self._guard(writer.flush)
            self._last_flush = now

    def summary(self, custom_data: Mapping[str, str] | None = None) -> BagSummary:
        start = self._start_ns or 0
        return BagSummary(
            list(self.files),
            list(self._topics.values()),
            start,
            self._end_ns or start,
            {**self.episode, **(custom_data or {})},
            self.options.compression,
        )

    def close(self, custom_data: Mapping[str, str] | None = None) -> BagSummary | None:
        """Finish the MCAP file (summary and index) and write metadata.yaml; safe to repeat."""
        writer, self._writer = self._writer, None
        if writer is None:
            return None
        summary = self.summary(custom_data)
        try:
            writer.add_metadata(EPISODE_RECORD, dict(summary.custom_data))
            writer.finish()
            summary.write(self.folder)
        except OSError as e:
            if e.errno == errno.ENOSPC:
                raise DiskFullError(
                    f"disk full while closing {self.path}; "
                    f"run `audio-vla bag recover {self.folder}`"
                ) from e
            raise RecordingError(f"cannot finish {self.path}: {e}") from e
        finally:
            self._close_stream()
        return summary

    def abandon(self) -> None:
        """Close the file without a summary (after a disk error): complete chunks stay readable."""
        self._writer = None
        self._close_stream()

    def _close_stream(self) -> None:
        stream, self._stream = self._stream, None
        if stream is not None:
            try:
                stream.close()
            except OSError:
                pass  # the disk is full: what could not be flushed is lost, the rest stays

    def _require(self) -> Writer:
        if self._writer is None:
            raise RecordingError(f"{self.path} is not open")
        return self._writer

    def _guard(self, action) -> Any:
        try:
            return action()
        except OSError as e:
            if e.errno in (errno.ENOSPC, errno.EDQUOT):
                raise DiskFullError(f"disk full writing {self.path}: episode stopped") from e
            raise RecordingError(f"cannot write {self.path}: {e}") from e
