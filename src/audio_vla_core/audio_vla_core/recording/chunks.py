"""An MCAP file walked record by record, its chunks each found intact or damaged, so that a
damaged chunk costs its own messages and nothing else.

The walk reads the file once from the start. A chunk is damaged when its record does not parse,
does not decompress to its stated size, fails its CRC (when the writer stored one), or holds
records that do not add up. Where the record framing itself is broken (a flipped length), the
walk goes on at the next chunk: the one the summary's chunk index names, or, without a readable
summary, the next bytes that parse as a chunk header. The data section's and the summary's CRCs
are checked too, so damage outside the chunks is reported as well.
"""

from __future__ import annotations

import bisect
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
from typing import BinaryIO

import lz4.frame
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    McapRecord,
    Message,
    MessageIndex,
    Metadata,
    Schema,
)

MAGIC = b"\x89MCAP0\r\n"
_PREFIX = struct.Struct("<BQ")  # opcode, length of the record's fields
_CHUNK_HEAD = struct.Struct("<QQQII")  # start, end, uncompressed size, crc, compression length
_COMPRESSIONS = ("", "zstd", "lz4")
_MAX_RECORD = 1 << 31  # no record this recorder writes comes near; a larger length is damage
_FOOTER_SIZE = _PREFIX.size + 8 + 8 + 4
_READERS = {Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel, Opcode.METADATA: Metadata,
            Opcode.MESSAGE_INDEX: MessageIndex, Opcode.DATA_END: DataEnd}


class ChunkDamage(ValueError):
    """A chunk whose bytes are not what its record says."""


@dataclass
class ChunkReport:
    """One chunk: where it is, the log times it spans, and what is wrong with it ("" if
    nothing). ``messages`` counts what it holds: read from it when intact, from its message
    index records when damaged (None where those were lost too)."""

    number: int
    offset: int
    start_ns: int
    end_ns: int
    messages: int | None = None
    damage: str = ""
    records: list[McapRecord] = field(default_factory=list, repr=False)


@dataclass
class FileWalk:
    """What a walk found in one file: its schemas, channels and metadata records, every chunk,
    and the damage outside chunks (``problems``)."""

    path: Path
    size: int = field(init=False)
    summary: bool = False  # a readable footer and summary section
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    chunks: list[ChunkReport] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.size = self.path.stat().st_size

    @property
    def damaged(self) -> list[ChunkReport]:
        return [c for c in self.chunks if c.damage]

    @property
    def intact(self) -> bool:
        """Nothing damaged or missing: the file can be read as it is."""
        return self.summary and not self.problems and not self.damaged


def decode_chunk(chunk: Chunk) -> bytes:
    """The records of ``chunk``, decompressed, checked against its size, CRC and framing."""
    try:
        if chunk.compression == "zstd":
            data = zstandard.ZstdDecompressor().decompress(
                chunk.data, max_output_size=chunk.uncompressed_size)
        elif chunk.compression == "lz4":
            data = lz4.frame.decompress(chunk.data)
        elif chunk.compression == "":
            data = chunk.data
        else:
            raise ChunkDamage(f"unknown compression {chunk.compression!r}")
    except (zstandard.ZstdError, RuntimeError) as e:
        raise ChunkDamage(f"does not decompress ({e})") from None
    if len(data) != chunk.uncompressed_size:
        raise ChunkDamage(f"decompresses to {len(data)} bytes, not {chunk.uncompressed_size}")
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise ChunkDamage("CRC mismatch")
    offset = 0
    while offset < len(data):
        if offset + _PREFIX.size > len(data):
            raise ChunkDamage(f"a record header is cut off at byte {offset}")
        opcode, length = _PREFIX.unpack_from(data, offset)
        offset += _PREFIX.size + length
        if offset > len(data):
            raise ChunkDamage(f"a record runs {offset - len(data)} bytes past the chunk's end")
        if opcode == Opcode.MESSAGE and length < 22:
            raise ChunkDamage(f"a message record of {length} bytes")
    return data


def chunk_records(data: bytes) -> list[McapRecord]:
    """The schema, channel and message records of decoded chunk data (from ``decode_chunk``)."""
    records: list[McapRecord] = []
    offset = 0
    while offset < len(data):
        opcode, length = _PREFIX.unpack_from(data, offset)
        body = data[offset + _PREFIX.size : offset + _PREFIX.size + length]
        offset += _PREFIX.size + length
        if opcode == Opcode.MESSAGE:
            records.append(Message.read(ReadDataStream(BytesIO(body)), length))
        elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
            records.append(_parse(opcode, body))
    return records


def _parse(opcode: int, body: bytes) -> McapRecord:
    try:
        return _READERS[opcode].read(ReadDataStream(BytesIO(body)))
    except Exception as e:  # any parse failure of damaged bytes (struct, EOF, UTF-8, ...)
        raise ChunkDamage(f"a {Opcode(opcode).name.lower()} record does not parse "
                          f"({type(e).__name__})") from None


def parse_chunk(body: bytes) -> Chunk:
    """A chunk record's fields (``body``: the bytes after its opcode and length)."""
    if len(body) < _CHUNK_HEAD.size:
        raise ChunkDamage("its header is cut off")
    start, end, size, crc, name_length = _CHUNK_HEAD.unpack_from(body)
    at = _CHUNK_HEAD.size
    try:
        compression = body[at : at + name_length].decode()
    except UnicodeDecodeError:
        raise ChunkDamage("its compression name is not text") from None
    at += name_length
    if compression not in _COMPRESSIONS or at + 8 > len(body):
        raise ChunkDamage(f"its header is damaged (compression {compression[:8]!r})")
    (data_length,) = struct.unpack_from("<Q", body, at)
    if at + 8 + data_length != len(body):
        raise ChunkDamage("its data length disagrees with the record's")
    return Chunk(compression=compression, data=body[at + 8 :], message_end_time=end,
                 message_start_time=start, uncompressed_crc=crc, uncompressed_size=size)


def read_chunk_at(stream: BinaryIO, index: ChunkIndex) -> Chunk:
    """The chunk that a chunk index entry points at, read within its stated length."""
    stream.seek(index.chunk_start_offset)
    head = stream.read(_PREFIX.size)
    if len(head) < _PREFIX.size:
        raise ChunkDamage("the file ends before it")
    opcode, length = _PREFIX.unpack(head)
    if opcode != Opcode.CHUNK or _PREFIX.size + length != index.chunk_length:
        raise ChunkDamage("the chunk index does not point at a chunk of its length")
    body = stream.read(length)
    if len(body) != length:
        raise ChunkDamage("the file ends inside it")
    return parse_chunk(body)


def _summary_index(stream: BinaryIO) -> tuple[list[ChunkIndex], dict, dict] | None:
    """The summary's chunk index, schemas and channels (None if unreadable)."""
    try:
        summary = make_reader(stream).get_summary()
    except Exception:  # a damaged footer or summary: the walk does without it
        return None
    if summary is None:
        return None
    chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    return chunks, dict(summary.schemas), dict(summary.channels)


class _Walker:
    """One pass over the file; fills ``walk`` and yields each chunk as it is checked."""

    def __init__(self, walk: FileWalk, stream: BinaryIO, validate_crcs: bool) -> None:
        self.walk = walk
        self.stream = stream
        self.validate_crcs = validate_crcs
        self.index: dict[int, ChunkIndex] = {}  # chunk start offset -> its summary entry
        self.offsets: list[int] = []
        self.crc = 0  # running CRC of the data section while it is read in sequence
        self.crc_valid = True

    def run(self) -> Iterator[ChunkReport]:
        walk = self.walk
        found = _summary_index(self.stream)
        if found is not None and self.validate_crcs and not self._summary_crc_matches():
            walk.problems.append("summary CRC mismatch (its chunk index is not used)")
            found = None
        if found is not None:
            chunks, schemas, channels = found
            self.index = {c.chunk_start_offset: c for c in chunks}
            self.offsets = sorted(self.index)
            walk.summary = True
            walk.schemas.update(schemas)
            walk.channels.update(channels)
        self._check_magic()
        offset: int | None = len(MAGIC)
        last: ChunkReport | None = None
        while offset is not None and offset < walk.size:
            head = self._read(offset, _PREFIX.size)
            if len(head) < _PREFIX.size:
                walk.problems.append(f"ends inside a record header at byte {offset}")
                break
            opcode, length = _PREFIX.unpack(head)
            if opcode in (Opcode.DATA_END, Opcode.FOOTER):
                self._data_end(offset, opcode, length)
                break
            end = offset + _PREFIX.size + length
            if opcode == 0 or opcode > Opcode.DATA_END or length > _MAX_RECORD:
                offset, last = self._resync(offset, "record framing is broken"), None
                continue
            if end > walk.size:
                if walk.summary or self._search(offset + 1) is not None:
                    offset, last = self._resync(offset, "a record runs past the end"), None
                else:
                    walk.problems.append(f"ends inside a record at byte {offset} (the "
                                         f"recorder stopped while writing)")
                    break
                continue
            following = self._next_indexed(offset)
            if following is not None and following < end:
                self.crc_valid = False  # a length runs into the next chunk: jump to it
                end = following
            self.crc = zlib.crc32(head, self.crc)
            body = self._read(offset + _PREFIX.size, end - offset - _PREFIX.size)
            self.crc = zlib.crc32(body, self.crc)
            if opcode == Opcode.CHUNK:
                last = self._chunk_report(offset, body)
                walk.chunks.append(last)
                yield last
                last.records = []  # the caller has them; memory stays one chunk
            elif opcode == Opcode.MESSAGE_INDEX and last is not None:
                self._count_index(last, body)
            elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL, Opcode.METADATA):
                self._top_level(opcode, body, offset)
            offset = end
        else:
            if offset is not None:
                walk.problems.append("has no footer (the recorder did not finish it)")
        if not walk.summary and not any(word in p for p in walk.problems
                                        for word in ("footer", "ends inside", "summary")):
            walk.problems.append("has no readable summary (chunk index)")

    def _read(self, offset: int, length: int) -> bytes:
        self.stream.seek(offset)
        return self.stream.read(length)

    def _check_magic(self) -> None:
        if self._read(0, len(MAGIC)) == MAGIC:
            self.crc = zlib.crc32(MAGIC)
        else:
            self.walk.problems.append("does not start with the MCAP magic")
            self.crc_valid = False
        if self.walk.size >= 2 * len(MAGIC) and \
                self._read(self.walk.size - len(MAGIC), len(MAGIC)) != MAGIC:
            self.walk.problems.append("does not end with the MCAP magic")

    def _next_indexed(self, offset: int) -> int | None:
        at = bisect.bisect_right(self.offsets, offset)
        return self.offsets[at] if at < len(self.offsets) else None

    def _chunk_report(self, offset: int, body: bytes) -> ChunkReport:
        indexed = self.index.get(offset)
        number = len(self.walk.chunks)
        try:
            chunk = parse_chunk(body)
        except ChunkDamage as e:
            return self._damaged(number, offset, str(e))
        if indexed is not None and (indexed.message_start_time, indexed.message_end_time) != (
                chunk.message_start_time, chunk.message_end_time):
            return self._damaged(number, offset, "its header disagrees with the chunk index")
        if not self.validate_crcs:
            chunk.uncompressed_crc = 0
        report = ChunkReport(number, offset, chunk.message_start_time, chunk.message_end_time)
        try:
            report.records = chunk_records(decode_chunk(chunk))
        except ChunkDamage as e:
            report.damage = str(e)
            report.messages = self._indexed_count(offset)
            return report
        report.messages = sum(isinstance(r, Message) for r in report.records)
        for record in report.records:
            if isinstance(record, Schema):
                self.walk.schemas.setdefault(record.id, record)
            elif isinstance(record, Channel):
                self.walk.channels.setdefault(record.id, record)
        return report

    def _damaged(self, number: int, offset: int, damage: str) -> ChunkReport:
        """A damaged chunk, with its span and count from the summary where it has them."""
        indexed = self.index.get(offset)
        if indexed is None:
            return ChunkReport(number, offset, 0, 0, damage=damage)
        return ChunkReport(number, offset, indexed.message_start_time, indexed.message_end_time,
                           self._indexed_count(offset), damage)

    def _indexed_count(self, offset: int) -> int | None:
        """Messages in the chunk at ``offset`` by its message index records (None: unknown)."""
        indexed = self.index.get(offset)
        if indexed is None:
            return None
        count = 0
        for at in indexed.message_index_offsets.values():
            head = self._read(at, _PREFIX.size)
            if len(head) < _PREFIX.size:
                return None
            opcode, length = _PREFIX.unpack(head)
            if opcode != Opcode.MESSAGE_INDEX or length > _MAX_RECORD:
                return None
            try:
                count += len(_parse(opcode, self._read(at + _PREFIX.size, length)).records)
            except ChunkDamage:
                return None
        return count

    def _count_index(self, report: ChunkReport, body: bytes) -> None:
        try:
            index = _parse(Opcode.MESSAGE_INDEX, body)
        except ChunkDamage as e:
            self.walk.problems.append(f"a message index after chunk {report.number} is "
                                      f"damaged: {e}")
            return
        if report.damage and not self.index:
            report.messages = (report.messages or 0) + len(index.records)

    def _top_level(self, opcode: int, body: bytes, offset: int) -> None:
        try:
            record = _parse(opcode, body)
        except ChunkDamage as e:
            self.walk.problems.append(f"byte {offset}: {e}")
            return
        if isinstance(record, Schema):
            self.walk.schemas.setdefault(record.id, record)
        elif isinstance(record, Channel):
            self.walk.channels.setdefault(record.id, record)
        else:
            self.walk.metadata[record.name] = dict(record.metadata)

    def _data_end(self, offset: int, opcode: int, length: int) -> None:
        if opcode != Opcode.DATA_END:
            self.walk.problems.append(f"has no data end record before its footer (byte "
                                      f"{offset})")
            return
        body = self._read(offset + _PREFIX.size, min(length, 4))
        expected = struct.unpack("<I", body)[0] if len(body) == 4 else 0
        if self.validate_crcs and expected and self.crc_valid and expected != self.crc:
            self.walk.problems.append("data section CRC mismatch (damage outside the chunks)")

    def _summary_crc_matches(self) -> bool:
        """False only where the footer holds a summary CRC and the summary fails it."""
        footer = self._read(self.walk.size - _FOOTER_SIZE - len(MAGIC), _FOOTER_SIZE)
        if len(footer) != _FOOTER_SIZE or footer[0] != Opcode.FOOTER:
            return True
        record = Footer.read(ReadDataStream(BytesIO(footer[_PREFIX.size:])))
        if not record.summary_crc or not 0 < record.summary_start < self.walk.size:
            return True
        covered = self._read(record.summary_start,
                             self.walk.size - len(MAGIC) - 4 - record.summary_start)
        return zlib.crc32(covered) == record.summary_crc

    def _resync(self, offset: int, why: str) -> int | None:
        """The next chunk after broken framing at ``offset``; what lies between is lost."""
        self.crc_valid = False
        target = self._next_indexed(offset)
        if target is None and not self.walk.summary:
            target = self._search(offset + 1)
        lost_to = target if target is not None else self.walk.size
        self.walk.problems.append(f"bytes {offset}-{lost_to} are unreadable ({why})")
        for start in self.offsets:
            if offset <= start < lost_to and start not in self._seen():
                self.walk.chunks.append(self._damaged(
                    len(self.walk.chunks), start,
                    "unreadable (the record framing before it is broken)"))
        return target

    def _seen(self) -> set[int]:
        return {c.offset for c in self.walk.chunks}

    def _search(self, offset: int) -> int | None:
        """The next offset at which a plausible chunk record starts (without a summary)."""
        window = 1 << 22
        opcode = bytes([Opcode.CHUNK])
        while offset < self.walk.size:
            buf = self._read(offset, window)
            at = buf.find(opcode)
            while at >= 0:
                if self._plausible_chunk(offset + at):
                    return offset + at
                at = buf.find(opcode, at + 1)
            offset += window
        return None

    def _plausible_chunk(self, offset: int) -> bool:
        head = self._read(offset, _PREFIX.size + _CHUNK_HEAD.size + 4)
        if len(head) < _PREFIX.size + _CHUNK_HEAD.size:
            return False
        _, length = _PREFIX.unpack_from(head)
        start, end, size, _, name_length = _CHUNK_HEAD.unpack_from(head, _PREFIX.size)
        name = head[_PREFIX.size + _CHUNK_HEAD.size:][:name_length]
        return (offset + _PREFIX.size + length <= self.walk.size and start <= end
                and size < _MAX_RECORD and name_length <= 4
                and name.decode(errors="replace") in _COMPRESSIONS)


def walk_chunks(walk: FileWalk, *, validate_crcs: bool = True) -> Iterator[ChunkReport]:
    """Every chunk of ``walk.path`` in file order, intact ones with their records (kept only
    until the next is read); what else the walk finds is filled into ``walk`` as it goes."""
    with walk.path.open("rb") as stream:
        yield from _Walker(walk, stream, validate_crcs).run()


def walk_file(path: Path, *, validate_crcs: bool = True) -> FileWalk:
    """The whole walk of ``path``, without the records."""
    walk = FileWalk(path)
    for _ in walk_chunks(walk, validate_crcs=validate_crcs):
        pass
    return walk
