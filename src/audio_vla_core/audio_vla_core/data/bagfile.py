"""Random access to one episode's MCAP files through their chunk indexes.

A message is located by (chunk, offset): the chunk's place among the bag's chunks (file by
file, in file order; a split bag has several files) and the byte offset of its record inside
the decompressed chunk. Reading a message decompresses
only its chunk (the mcap library reads the index and decompresses), and the last few
decompressed chunks are kept, because the images and audio of one step, and of neighbouring
steps, sit in the same few chunks. Payloads are memoryviews into the cached chunk: an image
is not copied until it is decoded.
"""

from __future__ import annotations

import logging
import os
import struct
from collections import OrderedDict
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import BinaryIO, NamedTuple

from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import ChunkIndex

from audio_vla_core.data.errors import DatasetError
from audio_vla_core.recording.chunks import ChunkDamage, decode_chunk, read_chunk_at

log = logging.getLogger(__name__)

_RECORD = struct.Struct("<BQ")  # opcode, length of the record's fields
_MESSAGE = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time


class DamagedChunk(DatasetError):
    """A chunk that does not decompress, fails its CRC or holds records that do not add up."""


class Locator(NamedTuple):
    chunk: int  # position among the bag's chunks: its files in order, each in file order
    offset: int  # byte offset of the message record in the decompressed chunk


class RawMessage(NamedTuple):
    topic: str
    locator: Locator
    data: memoryview


class _Chunk(NamedTuple):
    file: int
    index: ChunkIndex


class BagFile:
    """A bag's open MCAP files (one, or a split bag's several, in order); handles are per
    process (reopened after a fork, e.g. in DataLoader workers)."""

    def __init__(self, paths: Sequence[Path], cache_chunks: int = 8) -> None:
        self.paths = list(paths)
        self.folder = self.paths[0].parent  # for messages
        self.cache_chunks = cache_chunks
        self.chunks_decoded = 0
        self.bytes_read = 0
        self.damaged: list[str] = []  # chunks left out by scan(), one line each
        self._files: list[BinaryIO] = []
        self._pid = -1
        self._cache: OrderedDict[int, memoryview] = OrderedDict()
        self._open()

    def _open(self) -> None:
        self._chunks: list[_Chunk] = []
        self._topics: list[dict[int, str]] = []  # per file: channel id -> topic
        self.types: dict[str, str] = {}
        for number, path in enumerate(self.paths):
            summary = self._summary(path)
            self._chunks += [_Chunk(number, c) for c in
                             sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)]
            self._topics.append({cid: ch.topic for cid, ch in summary.channels.items()})
            self.types.update({
                ch.topic: summary.schemas[ch.schema_id].name if ch.schema_id else ""
                for ch in summary.channels.values()
            })
        self._pid = os.getpid()

    def _summary(self, path: Path):
        recover = f"if its recorder died, run `audio-vla bag recover {path.parent}`"
        try:
            self._files.append(path.open("rb"))
            summary = make_reader(self._files[-1]).get_summary()
        except OSError as e:
            self.close()
            raise DatasetError(f"cannot read {path}: {e.strerror or e}") from e
        except Exception as e:  # a damaged footer or summary, in whatever way it fails
            self.close()
            raise DatasetError(f"{path} has no readable index; {recover}") from e
        if summary is None or not summary.chunk_indexes:
            self.close()
            raise DatasetError(f"{path} has no chunk index; {recover}")
        return summary

    def close(self) -> None:
        """Close the files; safe to repeat. Reading again reopens them."""
        files, self._files = self._files, []
        for file in files:
            file.close()
        self._cache.clear()

    def __enter__(self) -> BagFile:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __getstate__(self) -> dict:
        """Pickled (to DataLoader workers) without the file handles or decoded chunks."""
        return {**self.__dict__, "_files": [], "_pid": -1, "_cache": OrderedDict()}

    @property
    def chunk_count(self) -> int:
        return len(self._chunks)

    def _chunk(self, number: int) -> memoryview:
        if not self._files or self._pid != os.getpid():
            self.close()
            self._open()
        data = self._cache.get(number)
        if data is not None:
            self._cache.move_to_end(number)
            return data
        file, index = self._chunks[number]
        try:
            data = memoryview(decode_chunk(read_chunk_at(self._files[file], index)))
        except OSError as e:
            raise DatasetError(f"{self.paths[file]}: cannot read chunk {number}: "
                               f"{e.strerror or e}") from e
        except ChunkDamage as e:
            raise DamagedChunk(f"{self.paths[file]}: chunk {number} (byte "
                               f"{index.chunk_start_offset}) is damaged: {e}") from None
        self.chunks_decoded += 1
        self.bytes_read += index.chunk_length
        self._cache[number] = data
        if len(self._cache) > self.cache_chunks:
            self._cache.popitem(last=False)
        return data

    def scan(self) -> Iterator[RawMessage]:
        """Every message of the intact chunks once, chunk by chunk in file order (for building
        an index). A damaged chunk is skipped with one warning and listed in ``damaged``."""
        for number, (file, _) in enumerate(self._chunks):
            try:
                messages = self._messages(number, self._topics[file])
            except DamagedChunk as e:
                log.warning("%s; its messages are left out", e)
                self.damaged.append(str(e))
                continue
            yield from messages

    def _messages(self, number: int, topics: dict[int, str]) -> list[RawMessage]:
        data = self._chunk(number)
        messages = []
        offset = 0
        while offset < len(data):
            opcode, length = _RECORD.unpack_from(data, offset)
            if opcode == Opcode.MESSAGE:
                channel = _MESSAGE.unpack_from(data, offset + _RECORD.size)[0]
                if channel not in topics:
                    raise DamagedChunk(f"{self.folder}: chunk {number} holds a message of "
                                       f"channel {channel}, which the file never declares")
                payload = data[offset + _RECORD.size + _MESSAGE.size :
                               offset + _RECORD.size + length]
                messages.append(RawMessage(topics[channel], Locator(number, offset), payload))
            offset += _RECORD.size + length
        return messages

    def read(self, locator: Locator) -> memoryview:
        """The serialized message at ``locator`` (decompressing at most its chunk)."""
        data = self._chunk(locator.chunk)
        opcode, length = _RECORD.unpack_from(data, locator.offset)
        if opcode != Opcode.MESSAGE:
            raise DatasetError(f"{self.folder}: no message at {locator}; the index is stale")
        start = locator.offset + _RECORD.size
        return data[start + _MESSAGE.size : start + length]
