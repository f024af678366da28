"""The in-process targets: each decoder or parser, its documented errors, its inputs.

A target's ``setup`` imports the code under test (so a worker can point ``sys.path`` at another
checkout first) and builds its corpus of valid inputs from that checkout's own files;
``generate`` makes one case, ``call`` runs it, and ``oracle`` names what is wrong with an input
the target accepted (None when nothing is).
"""
from __future__ import annotations

import contextlib
import dataclasses
import functools
import io
import math
import random
import re
import sys
import types
import typing
from pathlib import Path
from typing import Any

from mutate import Documents, mutate_bytes, random_bytes


def shorten(value: Any, limit: int = 160) -> str:
    text = repr(value)
    return text if len(text) <= limit else f"{text[:limit - 20]}...({len(text)} chars)"


class Target:
    """One decoder: ``expected`` are the exception types its documentation allows."""

    expected: tuple[type[BaseException], ...] = ()

    def __init__(self, root: Path, tmp: Path) -> None:
        self.root, self.tmp = root, tmp

    def setup(self) -> None:
        """Import the code under test and build the corpus (in the worker)."""

    def generate(self, rng: random.Random) -> Any:
        raise NotImplementedError

    def call(self, case: Any) -> Any:
        raise NotImplementedError

    def oracle(self, case: Any, result: Any) -> str | None:
        return None

    def show(self, case: Any) -> str:
        return shorten(case)


class CanFrames(Target):
    """(CAN id, data) -> ``piper_driver.protocol.decode_frame``."""

    def setup(self) -> None:
        from piper_driver.errors import ProtocolError
        from piper_driver.protocol import FRAME_TYPES, decode_frame, joint_command_frames
        from piper_driver.sim.device import SimConfig, SimulatedPiper
        from piper_driver.sim.link import RawFrame
        from piper_driver.sim.model import ModelConfig

        self.expected = (ProtocolError,)
        self.decode = decode_frame
        sim = SimulatedPiper(SimConfig(model=ModelConfig(enabled=True)))
        commands = joint_command_frames([0.5, 1.0, -1.0, 0.5, 0.5, 0.5])
        for frame in commands:
            sim.receive(RawFrame(frame.can_id, frame.encode()))
        frames = [f for tick in range(40) for f in sim.tick(tick * 0.005)] + list(commands)
        self.corpus = [(f.can_id, f.encode()) for f in frames]
        self.corpus += [(can_id, bytes(8)) for cls in FRAME_TYPES for can_id in cls.IDS]
        self.ids = sorted({can_id for can_id, _ in self.corpus})

    def generate(self, rng: random.Random) -> tuple[int, bytes]:
        if rng.random() < 0.1:
            return rng.randrange(1 << 29), random_bytes(rng, 12)
        can_id, data = rng.choice(self.corpus)
        roll = rng.random()
        if roll < 0.15:
            can_id = rng.choice((0, 0x7FF, 0x800, (1 << 29) - 1, rng.randrange(0x800),
                                 rng.choice(self.ids) + rng.choice((-1, 1, 0x100))))
        if roll > 0.05:
            data = mutate_bytes(rng, data, [d for _, d in self.corpus[:20]])
        return can_id, data

    def call(self, case: tuple[int, bytes]) -> Any:
        return self.decode(*case)


class SlcanLines(Target):
    """An SLCAN frame command (no CR) -> ``piper_driver.sim.slcan.parse_frame``; an accepted
    line must be canonical: hex id of the right width, a length digit, exactly that many bytes."""

    expected = (ValueError,)
    _CANONICAL = re.compile(rb"(?:[tr][0-9A-Fa-f]{3}|[TR][0-9A-Fa-f]{8})[0-8](?:[0-9A-Fa-f]{2})*")
    _TOKENS = (b"-", b"+", b" ", b"_", b"\t", b"0x", b"9", b"F", b"\x00", b"\xff", b"t", b"T",
               b"r", b"R", b"\r", b"\n", b"\xd9\xa3")

    def setup(self) -> None:
        from piper_driver.sim.link import RawFrame
        from piper_driver.sim.slcan import encode_frame, parse_frame

        self.parse, self.encode = parse_frame, encode_frame
        rng = random.Random(0)
        frames = [RawFrame(rng.randrange(0x800), rng.randbytes(n)) for n in range(9)]
        frames += [RawFrame(rng.randrange(1 << 29), rng.randbytes(n), extended=True)
                   for n in range(9)]
        frames += [RawFrame(0x2A5, bytes(n), remote=True) for n in (0, 8)]
        frames += [RawFrame(0x1FFFFFFF, bytes(8), extended=True, remote=True),
                   RawFrame(0, b""), RawFrame(0x7FF, bytes(8))]
        self.corpus = [encode_frame(f)[:-1] for f in frames]

    def generate(self, rng: random.Random) -> bytes:
        if rng.random() < 0.1:
            return rng.choice(b"tTrR").to_bytes(1, "big") + random_bytes(rng, 24)
        return mutate_bytes(rng, rng.choice(self.corpus), self.corpus, self._TOKENS)

    def call(self, case: bytes) -> Any:
        return self.parse(case)

    def oracle(self, case: bytes, result: Any) -> str | None:
        again = self.encode(result)[:-1]
        if not self._CANONICAL.fullmatch(case) or again[:1] + again[1:].upper() != \
                case[:1] + case[1:].upper():
            return f"AcceptedMalformedLine {shorten(result, 100)}"
        return None


class ScaleLines(Target):
    """A decoded serial line -> ``FORMATS[name].parse``; an accepted reading is finite grams."""

    _CORPUS = {
        "status": ("ST,GS,+  5.00 g", "US,NT,-0.25 kg", "ST,+00005.00  g", "OL,GS,+9999.9 g",
                   "QT,+00012 PC", "ST,GS,+1.5000 oz", "US,GS,   .5 lb"),
        "plain": ("+0005.00 g", "   5.00 g", "0.012 kg ?", "-1.5 lb", "12 ct", "+ 3.2 ozt"),
        "sics": ("S S      5.00 g", "S D      5.02 g", "S I", "S +", "S -", "ES", "EL",
                 "S S     -0.123 kg"),
    }
    _TOKENS = (b"\t", b"\x0b", b"\x0c", b"\x1c", b"\x1f", b" ", b"+", b"-", b".", b"?", b"e5",
               b"9" * 400, b"kg", b"ozt", b"G", b",", b"ST,", b"US,", b"S S ", b"\xa0", b"\xff",
               b"\x00", b"_", b"1_000")

    def __init__(self, root: Path, tmp: Path, fmt: str) -> None:
        super().__init__(root, tmp)
        self.fmt = fmt

    def setup(self) -> None:
        from audio_vla_core.tcr.scale_protocol import FORMATS, GRAMS_PER_UNIT, ScaleParseError

        self.expected = (ScaleParseError,)
        self.parse, self.units = FORMATS[self.fmt].parse, GRAMS_PER_UNIT
        self.corpus = [line.encode() for line in self._CORPUS[self.fmt]]

    def generate(self, rng: random.Random) -> str:
        data = (random_bytes(rng, 30) if rng.random() < 0.1
                else mutate_bytes(rng, rng.choice(self.corpus), self.corpus, self._TOKENS))
        if rng.random() < 0.5:  # as ScaleReader hands lines over
            return data.decode("ascii", "replace").strip()
        return data.decode("latin-1")

    def call(self, case: str) -> Any:
        return self.parse(case)

    def oracle(self, case: str, result: Any) -> str | None:
        if not math.isfinite(result.grams) or result.unit not in self.units:
            return f"AcceptedNonFiniteOrUnknownUnit {shorten(result, 100)}"
        return None


class _Documents(Target):
    """A YAML or JSON file, written to a temporary folder for the function that reads it."""

    as_json = False

    def sources(self) -> list[Path]:
        raise NotImplementedError

    def setup(self) -> None:
        self.mutator = Documents(self.sources(), as_json=self.as_json)

    def generate(self, rng: random.Random) -> bytes:
        return self.mutator(rng)

    def show(self, case: bytes) -> str:
        return self.mutator.show(case)

    def write(self, case: bytes, name: str) -> Path:
        path = self.tmp / name
        path.parent.mkdir(exist_ok=True)
        path.write_bytes(case)
        return path


class LaunchProfiles(_Documents):
    """A profile file -> ``launch.profile.load_profile`` against the checkout's ros2_ws."""

    def sources(self) -> list[Path]:
        return sorted((self.root / "ros2_ws" / "launch").glob("*.yaml"))

    def setup(self) -> None:
        from audio_vla_core.errors import ConfigError
        from audio_vla_core.launch.profile import load_profile

        super().setup()
        self.expected = (ConfigError,)
        self.load_profile = load_profile

    def call(self, case: bytes) -> Any:
        return self.load_profile(str(self.write(case, "profile.yaml")),
                                 self.root / "ros2_ws")


class BagMetadata(_Documents):
    """A bag's metadata.yaml -> ``recording.inspect.read_metadata``."""

    def sources(self) -> list[Path]:
        return sorted((self.root / "bags" / "samples").glob("*/metadata.yaml"))

    def setup(self) -> None:
        from audio_vla_core.recording.errors import BagError
        from audio_vla_core.recording.inspect import read_metadata

        super().setup()
        self.expected = (BagError,)
        self.read = read_metadata

    def call(self, case: bytes) -> Any:
        return self.read(self.write(case, "bag/metadata.yaml").parent)


class BagInfo(BagMetadata):
    """The same metadata.yaml through `audio-vla bag info` in-process: any exception that
    leaves ``cli.main.main`` would be a traceback on the command line."""

    def setup(self) -> None:
        from audio_vla_core.cli.main import main

        super().setup()
        self.expected = ()
        self.main = main

    def call(self, case: bytes) -> Any:
        folder = self.write(case, "bag/metadata.yaml").parent
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            return self.main(["bag", "info", str(folder)])

    def oracle(self, case: bytes, result: Any) -> str | None:
        return None if result in (0, 2) else f"ExitCode{result}"


class CheckpointConfig(_Documents):
    """A checkpoint's config.json -> ``model.checkpoint.read_config``; an accepted config must
    hold a value of the declared type (numbers finite) in every field and no empty
    ``hf_config`` (which builds a default-size model)."""

    as_json = True

    def sources(self) -> list[Path]:
        return sorted((self.root / "checkpoints").glob("*/config.json"))

    def setup(self) -> None:
        from audio_vla_core.errors import ConfigError
        from audio_vla_core.model.checkpoint import WEIGHTS_FILE, read_config
        from audio_vla_core.model.errors import CheckpointError

        super().setup()
        self.expected = (CheckpointError, ConfigError)
        self.read = read_config
        (self.tmp / "ckpt").mkdir(exist_ok=True)
        (self.tmp / "ckpt" / WEIGHTS_FILE).touch()

    def call(self, case: bytes) -> Any:
        return self.read(self.write(case, "ckpt/config.json").parent)

    def oracle(self, case: bytes, result: Any) -> str | None:
        return _typed(result, "model")


def _typed(value: Any, where: str) -> str | None:
    """Why a parsed config dataclass does not hold its declared types (None if it does)."""
    hints = typing.get_type_hints(type(value))
    for f in dataclasses.fields(value):
        item, at = getattr(value, f.name), f"{where}.{f.name}"
        if f.name == "hf_config" and item == {}:
            return f"AcceptedEmptyHfConfig ({at})"
        if not _fits(hints[f.name], item):
            return f"AcceptedBadValue ({at}={shorten(item, 40)})"
        inner = [(f"{at}[{i}]", e) for i, e in enumerate(item)] if isinstance(item, tuple) \
            else [(at, item)]
        for place, element in inner:
            found = _typed(element, place) if dataclasses.is_dataclass(element) else None
            if found:
                return found
    return None


def _fits(tp: Any, value: Any) -> bool:
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is Any:
        return True
    if origin in (typing.Union, types.UnionType):
        return any(_fits(a, value) for a in args)
    if origin is typing.Literal:
        return value in args
    if tp is type(None):
        return value is None
    if origin is tuple:
        if not isinstance(value, tuple):
            return False
        if len(args) == 2 and args[1] is Ellipsis:
            return all(_fits(args[0], v) for v in value)
        return len(args) == len(value) and all(
            _fits(a, v) for a, v in zip(args, value, strict=True))
    if origin is dict:
        return isinstance(value, dict) and all(isinstance(k, str) for k in value)
    if tp is float:  # a JSON number that becomes a finite float
        return isinstance(value, (int, float)) and not isinstance(value, bool) \
            and abs(value) <= sys.float_info.max
    if tp is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, origin or tp)


TARGETS: dict[str, Any] = {
    "can-frame": CanFrames,
    "slcan-line": SlcanLines,
    **{f"scale-{fmt}": functools.partial(ScaleLines, fmt=fmt) for fmt in ScaleLines._CORPUS},
    "launch-profile": LaunchProfiles,
    "bag-metadata": BagMetadata,
    "bag-info": BagInfo,
    "checkpoint-config": CheckpointConfig,
}
FILE_TARGETS = ("launch-profile", "bag-metadata", "bag-info", "checkpoint-config")
