"""Damaged copies of the checkout's sample bag, checkpoint, profiles and images, for the
command-line targets. Bag and checkpoint cases are ``(label, make)``, where ``make(dst)`` writes
the damaged copy at ``dst``; profile and image cases are the files' bytes and extra arguments."""
from __future__ import annotations

import json
import random
import shutil
import struct
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import zstandard
from mutate import LAUGHS, Documents, mutate_document

MAGIC = b"\x89MCAP0\r\n"
_RECORD = struct.Struct("<BQ")
_CHUNK_HEAD = struct.Struct("<QQQI")
_FOOTER_BYTES = _RECORD.size + 20 + len(MAGIC)
_QUICK_BAGS = ("intact", "flip-chunk", "truncate", "magic-only", "metadata-garbage")


Change = Callable[[bytes, random.Random], "bytes | None"]  # a file's bytes -> new (None: remove)


@dataclass(frozen=True)
class Chunk:
    offset: int  # of the record's opcode
    end: int  # one past the record
    data: int  # first byte of the compressed records
    size: int
    messages: int


@dataclass(frozen=True)
class BagDamage:
    """``damaged``: the MCAP bytes were changed, so `bag check` must report it; ``intact``:
    messages in the chunks the damage left alone (what `bag recover` must keep)."""

    label: str
    damaged: bool
    intact: int


def chunks(mcap: bytes) -> list[Chunk]:
    """The chunk records of an MCAP file, with the messages each holds."""
    found, pos = [], len(MAGIC)
    while pos < len(mcap) - _FOOTER_BYTES:
        opcode, length = _RECORD.unpack_from(mcap, pos)
        body = pos + _RECORD.size
        if opcode == 0x06:
            (name_len,) = struct.unpack_from("<I", mcap, body + _CHUNK_HEAD.size)
            name_end = body + _CHUNK_HEAD.size + 4 + name_len
            compression = mcap[name_end - name_len:name_end]
            (size,) = struct.unpack_from("<Q", mcap, name_end)
            data = name_end + 8
            found.append(Chunk(pos, body + length, data, size,
                               _count_messages(mcap[data:data + size], compression)))
        pos = body + length
    return found


def _count_messages(data: bytes, compression: bytes) -> int:
    if compression == b"zstd":
        data = zstandard.ZstdDecompressor().decompressobj().decompress(data)
    elif compression:
        raise ValueError(f"sample bag chunk compression {compression!r} is not handled")
    count, pos = 0, 0
    while pos < len(data):
        opcode, length = _RECORD.unpack_from(data, pos)
        count += opcode == 0x05
        pos += _RECORD.size + length
    return count


def summary_start(mcap: bytes) -> int:
    return struct.unpack_from("<Q", mcap, len(mcap) - _FOOTER_BYTES + _RECORD.size)[0]


# --- bags ----------------------------------------------------------------------------------------

class SampleBag:
    """The sample bag and its chunk layout; ``cases`` are its damaged copies."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        (self.mcap_path,) = sorted(folder.glob("*.mcap"))
        self.mcap = self.mcap_path.read_bytes()
        self.chunks = chunks(self.mcap)
        self.total = sum(c.messages for c in self.chunks)
        self.metadata = Documents([folder / "metadata.yaml"])

    def copy(self, dst: Path) -> tuple[bytearray, Path]:
        shutil.rmtree(dst, ignore_errors=True)
        shutil.copytree(self.folder, dst)
        return bytearray(self.mcap), dst / self.mcap_path.name

    def cases(self, rng_for: Callable[[int], random.Random], quick: bool
              ) -> Iterator[tuple[str, Callable[[Path], BagDamage]]]:
        kinds: list[tuple[str, int, Callable]] = [
            ("intact", 1, self._intact), ("flip-chunk", 3, self._flip_chunk),
            ("zero-chunk-run", 2, self._zero_run), ("zero-chunk", 1, self._zero_chunk),
            ("chunk-length", 1, self._chunk_length), ("truncate", 3, self._truncate),
            ("truncate-summary", 1, self._truncate_summary),
            ("flip-summary", 1, self._flip_summary),
            ("zero-end-magic", 1, self._zero_end_magic), ("magic-only", 1, self._magic_only),
            ("empty-mcap", 1, self._empty_mcap), ("random-mcap", 1, self._random_mcap),
            ("missing-mcap", 1, self._missing_mcap), ("metadata-garbage", 2, self._meta_garbage),
            ("metadata-types", 4, self._meta_types), ("metadata-missing", 1, self._meta_missing),
            ("metadata-empty", 1, self._meta_empty),
        ]
        if quick:
            kinds = [(name, 1, make) for name, _, make in kinds if name in _QUICK_BAGS]
        index = 0
        for name, count, make in kinds:
            for _ in range(count):
                rng = rng_for(index)
                index += 1
                yield name, lambda dst, make=make, rng=rng: make(rng, dst)

    def _write(self, path: Path, data: bytes | bytearray, label: str, damaged: bool,
               intact: int) -> BagDamage:
        path.write_bytes(data)
        return BagDamage(label, damaged, intact)

    def _intact(self, rng: random.Random, dst: Path) -> BagDamage:
        data, path = self.copy(dst)
        return self._write(path, data, "intact", False, self.total)

    def _pick(self, rng: random.Random) -> tuple[int, Chunk]:
        i = rng.randrange(len(self.chunks))
        return i, self.chunks[i]

    def _flip_chunk(self, rng: random.Random, dst: Path) -> BagDamage:
        data, path = self.copy(dst)
        i, c = self._pick(rng)
        bits = rng.choice((1, 4, 16))
        for _ in range(bits):
            data[c.data + rng.randrange(c.size)] ^= 1 << rng.randrange(8)
        return self._write(path, data, f"{bits} bit(s) flipped in chunk {i}", True,
                           self.total - c.messages)

    def _zero_run(self, rng: random.Random, dst: Path) -> BagDamage:
        data, path = self.copy(dst)
        i, c = self._pick(rng)
        n = rng.randint(64, min(4096, c.size))
        at = c.data + rng.randrange(c.size - n + 1)
        data[at:at + n] = bytes(n)
        return self._write(path, data, f"{n} bytes zeroed in chunk {i}", True,
                           self.total - c.messages)

    def _zero_chunk(self, rng: random.Random, dst: Path) -> BagDamage:
        data, path = self.copy(dst)
        i, c = self._pick(rng)
        data[c.data:c.data + c.size] = bytes(c.size)
        return self._write(path, data, f"chunk {i} zeroed", True, self.total - c.messages)

    def _chunk_length(self, rng: random.Random, dst: Path) -> BagDamage:
        data, path = self.copy(dst)
        i, c = self._pick(rng)
        struct.pack_into("<Q", data, c.offset + 1, 2**63)
        return self._write(path, data, f"chunk {i} record length 2**63", True,
                           self.total - c.messages)

    def _truncate(self, rng: random.Random, dst: Path) -> BagDamage:
        data, path = self.copy(dst)
        cut = rng.randint(len(MAGIC) + 1, summary_start(self.mcap) - 1)
        kept = sum(c.messages for c in self.chunks if c.end <= cut)
        return self._write(path, data[:cut], f"truncated at byte {cut}", True, kept)

    def _truncate_summary(self, rng: random.Random, dst: Path) -> BagDamage:
        data, path = self.copy(dst)
        cut = rng.randint(summary_start(self.mcap), len(data) - 1)
        return self._write(path, data[:cut], f"truncated in the summary at {cut}", True,
                           self.total)

    def _flip_summary(self, rng: random.Random, dst: Path) -> BagDamage:
        data, path = self.copy(dst)
        start = summary_start(self.mcap)
        at = rng.randrange(start, len(data) - _FOOTER_BYTES)
        data[at] ^= 0xFF
        return self._write(path, data, f"summary byte {at} inverted", True, self.total)

    def _zero_end_magic(self, rng: random.Random, dst: Path) -> BagDamage:
        data, path = self.copy(dst)
        data[-len(MAGIC):] = bytes(len(MAGIC))
        return self._write(path, data, "end magic zeroed", True, self.total)

    def _magic_only(self, rng: random.Random, dst: Path) -> BagDamage:
        _, path = self.copy(dst)
        return self._write(path, MAGIC, "8-byte .mcap (magic only)", True, 0)

    def _empty_mcap(self, rng: random.Random, dst: Path) -> BagDamage:
        _, path = self.copy(dst)
        return self._write(path, b"", "empty .mcap", True, 0)

    def _random_mcap(self, rng: random.Random, dst: Path) -> BagDamage:
        _, path = self.copy(dst)
        return self._write(path, MAGIC + rng.randbytes(4096), "magic + 4 KiB random", True, 0)

    def _missing_mcap(self, rng: random.Random, dst: Path) -> BagDamage:
        _, path = self.copy(dst)
        path.unlink()
        return BagDamage("the .mcap removed", True, 0)

    def _meta(self, dst: Path, text: bytes | None, label: str) -> BagDamage:
        self.copy(dst)
        meta = dst / "metadata.yaml"
        if text is None:
            meta.unlink()
        else:
            meta.write_bytes(text)
        return BagDamage(label, False, self.total)

    def _meta_garbage(self, rng: random.Random, dst: Path) -> BagDamage:
        return self._meta(dst, rng.randbytes(rng.choice((16, 4096))), "metadata.yaml random bytes")

    def _meta_types(self, rng: random.Random, dst: Path) -> BagDamage:
        doc = mutate_document(rng, self.metadata.docs[0], max_ops=2)
        return self._meta(dst, self.metadata.dump(doc), "metadata.yaml with changed types/keys")

    def _meta_missing(self, rng: random.Random, dst: Path) -> BagDamage:
        return self._meta(dst, None, "metadata.yaml removed")

    def _meta_empty(self, rng: random.Random, dst: Path) -> BagDamage:
        return self._meta(dst, b"", "metadata.yaml empty")


# --- checkpoints ---------------------------------------------------------------------------------

def checkpoint_cases(source: Path, rng_for: Callable[[int], random.Random], quick: bool
                     ) -> Iterator[tuple[str, Callable[[Path], None]]]:
    """Damaged copies of a checkpoint directory: weights, header, config.json, tokenizer."""
    weights = (source / "model.safetensors").read_bytes()
    (header_len,) = struct.unpack_from("<Q", weights)
    config = Documents([source / "config.json"], as_json=True)
    def edit(file: str, change: Change, rng: random.Random) -> Callable[[Path], None]:
        def make(dst: Path) -> None:
            shutil.rmtree(dst, ignore_errors=True)
            shutil.copytree(source, dst)
            path = dst / file
            new = change(path.read_bytes() if path.is_file() else b"", rng)
            if new is None and path.is_dir():
                shutil.rmtree(path)
            elif new is None:
                path.unlink()
            else:
                path.write_bytes(new)
        return make

    def flip(data: bytes, lo: int, hi: int, rng: random.Random) -> bytes:
        out = bytearray(data)
        for _ in range(rng.choice((1, 4))):
            out[rng.randrange(lo, hi)] ^= 1 << rng.randrange(8)
        return bytes(out)

    def config_with(change: Callable[[dict], None]) -> Change:
        def apply(text: bytes, rng: random.Random) -> bytes:
            doc = json.loads(text)
            change(doc["model"])
            return json.dumps(doc).encode()
        return apply

    cases: list[tuple[str, str, Change]] = [
        ("intact", "config.json", lambda d, r: d),
        ('config.json "llm": {}', "config.json", config_with(lambda m: m.update(llm={}))),
        ("config.json not UTF-8", "config.json",
         lambda d, r: d.replace(b'"tiny"', b'"ti\xffny"')),
        ("weights truncated in the tensors", "model.safetensors",
         lambda d, r: d[:r.randint(header_len + 9, len(d) - 1)]),
        ("weights truncated in the header", "model.safetensors",
         lambda d, r: d[:r.randint(9, header_len)]),
        ("weights truncated in the header length", "model.safetensors", lambda d, r: d[:4]),
        ("weights header bits flipped", "model.safetensors",
         lambda d, r: flip(d, 8, 8 + header_len, r)),
        ("weights header length 2**63", "model.safetensors",
         lambda d, r: struct.pack("<Q", 2**63) + d[8:]),
        ("config.json truncated", "config.json", lambda d, r: d[: len(d) // 2]),
        ("config.json proprio_dim as a string", "config.json",
         config_with(lambda m: m.update(proprio_dim="7"))),
        ("config.json image_size as a float", "config.json",
         config_with(lambda m: m["vision"].update(image_size=112.0))),
        ("tokenizer.json garbage", "tokenizer/tokenizer.json",
         lambda d, r: d[:100] + b"\xff" * 8),
        ("config.json mutant", "config.json",
         lambda d, r: config.dump(mutate_document(r, config.docs[0], 2))),
    ]
    if quick:
        cases = cases[:4]
    for i, (label, file, change) in enumerate(cases):
        yield label, edit(file, change, rng_for(i))


# --- profiles ------------------------------------------------------------------------------------

def profile_cases(workspace: Path, rng_for: Callable[[int], random.Random], quick: bool
                  ) -> Iterator[tuple[str, bytes, list[str]]]:
    """(label, profile text, extra `up` arguments): known-hard YAML, then seeded mutants."""
    valid = (workspace / "launch" / "sim.yaml").read_bytes()
    node = (b"nodes:\n  - name: n\n    package: audio_vla_core\n    executable: topic_monitor\n"
            b"    params: topic_monitor.yaml\n")
    cases = [
        ("intact", valid, []),
        ("deep nesting", b"nodes: " + b"[" * 5000 + b"]" * 5000 + b"\n", []),
        ("sequence as a mapping key", node + b"    parameters:\n      ? [a, b]\n      : 1\n", []),
        ("respawn_delay .inf", node + b"    respawn_delay: .inf\n    max_respawns: .inf\n", []),
        ("400-digit max_respawns", node + b"    max_respawns: " + b"9" * 400 + b"\n", []),
        ("long params name", node.replace(b"topic_monitor.yaml", b"p" * 300 + b".yaml"), []),
        ("not UTF-8", valid + b"\n# \xff\xfe\n", []),
        ("empty", b"", []),
        ("a scalar", b"42\n", []),
        ("recursive parameters", node + b"    parameters: &p {a: *p}\n", []),
        ("billion laughs in environment", node + b"    environment:\n" + b"".join(
            b"      " + line + b"\n" for line in LAUGHS.strip().split(b"\n")), []),
        ("--set without a value", valid, ["--set", "sim"]),
        ("--set unclosed YAML", valid, ["--set", "sim.seed=[[["]),
        ("--set 400 digits", valid, ["--set", "sim.seed=" + "9" * 400]),
    ]
    profiles = Documents(sorted((workspace / "launch").glob("*.yaml")))
    cases += [(f"mutant {i}", profiles(rng_for(i)), []) for i in range(3 if quick else 16)]
    yield from cases[:4] + cases[-3:] if quick else cases


# --- images --------------------------------------------------------------------------------------

def _board(width: int = 320, height: int = 240, marks: int = 6, seed: int = 0) -> np.ndarray:
    """A bright board on a grey wall with red strokes (BGR)."""
    img = np.full((height, width, 3), 90, np.uint8)
    x0, y0, x1, y1 = width // 5, height // 5, width * 4 // 5, height * 4 // 5
    img[y0:y1, x0:x1] = 235
    rng = np.random.default_rng(seed)
    for _ in range(marks if min(x1 - x0, y1 - y0) > 20 else 0):
        a = (int(rng.integers(x0 + 5, x1 - 5)), int(rng.integers(y0 + 5, y1 - 5)))
        b = (int(rng.integers(x0 + 5, x1 - 5)), int(rng.integers(y0 + 5, y1 - 5)))
        cv2.line(img, a, b, (40, 40, 220), 3)
    return img


def image_cases(quick: bool) -> Iterator[tuple[str, dict[str, bytes], list[str]]]:
    """(label, {file name: bytes}, `tcr whiteboard` arguments after the two images)."""
    def png(img: np.ndarray) -> bytes:
        return cv2.imencode(".png", img)[1].tobytes()

    before, after = png(_board()), png(_board(marks=2))
    corners = "64,48,256,48,256,192,64,192"
    pair = {"before.png": before, "after.png": after}
    cases: list[tuple[str, dict[str, bytes], list[str]]] = [
        ("intact, corners detected", pair, []),
        ("intact, corners given", pair, ["--corners", corners]),
    ]
    for label, img in (("1x1", _board(1, 1)), ("1 px wide", _board(1, 240)),
                       ("1 px high", _board(320, 1)), ("2x2", _board(2, 2)),
                       ("3x3", _board(3, 3)), ("black", np.zeros((240, 320, 3), np.uint8)),
                       ("white", np.full((240, 320, 3), 255, np.uint8)),
                       ("noise", np.random.default_rng(1).integers(0, 256, (240, 320, 3),
                                                                    dtype=np.uint8))):
        cases.append((f"{label} image", {"before.png": png(img), "after.png": png(img)}, []))
    gray = cv2.cvtColor(_board(), cv2.COLOR_BGR2GRAY)
    rgba = cv2.cvtColor(_board(), cv2.COLOR_BGR2BGRA)
    deep = _board().astype(np.uint16) * 257
    for label, data in (("grey PNG", png(gray)), ("RGBA PNG", png(rgba)), ("16-bit PNG", png(deep)),
                        ("truncated PNG", before[: len(before) // 2]), ("empty file", b""),
                        ("text file", b"not an image\n")):
        cases.append((label, {"before.png": before, "after.png": data}, []))
    cases += [
        ("images of different sizes", {"before.png": before,
                                       "after.png": png(_board(640, 480, 2))}, []),
        ("1 px wide, corners given", {"before.png": png(_board(1, 240)),
                                      "after.png": png(_board(1, 240))}, ["--corners", corners]),
        ("corners all one point", pair, ["--corners", "5,5,5,5,5,5,5,5"]),
        ("corners far outside", pair, ["--corners", "-1e9,-1e9,1e9,-1e9,1e9,1e9,-1e9,1e9"]),
        ("corners NaN", pair, ["--corners", ",".join(["nan"] * 8)]),
        ("seven corners", pair, ["--corners", "1,2,3,4,5,6,7"]),
        ("board 0x0 mm", pair, ["--corners", corners, "--board-mm", "0x0"]),
        ("board -1x5 mm", pair, ["--corners", corners, "--board-mm", "-1x5"]),
        ("board nan x inf mm", pair, ["--corners", corners, "--board-mm", "nanxinf"]),
        ("board one number", pair, ["--board-mm", "600"]),
        ("no markers", pair, ["--corners", corners, "--markers", ",,"]),
        ("unknown marker", pair, ["--corners", corners, "--markers", "purple"]),
    ]
    yield from cases[:3] + cases[-4:] if quick else cases
