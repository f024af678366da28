"""Lines of the usual lab-scale serial outputs -> weight in grams and the scale's stable flag.

Scales in continuous-output mode print one line per reading. The formats differ in how they
say "settled": a status field (``ST``/``US``), MT-SICS's ``S``/``D`` flag, a trailing ``?``,
or not at all (``stable`` is then None and the reader decides from the readings themselves).
A line that is not a weight (overload, busy, counting mode, garbage from a wrong baud rate)
raises :class:`ScaleParseError` with a short reason that the reader counts; so does anything
else a serial line can carry: the grammar is ASCII only (a scale speaks ASCII, so Unicode digits
and spaces are noise), a sign may be padded with spaces only, and a weight must be finite.
:func:`format_line` writes each format, for stand-in scales and round-trip tests.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass

from audio_vla_core.errors import AudioVlaError, ConfigError

# Grams per unit, for the units lab scales print (lower case).
GRAMS_PER_UNIT: dict[str, float] = {
    "g": 1.0,
    "kg": 1000.0,
    "mg": 0.001,
    "oz": 28.349523125,
    "lb": 453.59237,
    "ozt": 31.1034768,
    "dwt": 1.55517384,
    "ct": 0.2,
    "gn": 0.06479891,
}

# No two parts of a grammar can match the same characters, so matching takes linear time on a
# line of any length (``\d+\.?\d*`` or ``\s*[+-]?\s*`` would backtrack quadratically).
_NUMBER = r"(?P<value>(?:[+-] *)?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+))"
_UNIT = r"(?P<unit>[A-Za-z]+)"


@dataclass(frozen=True)
class RawReading:
    """One parsed line: the weight in grams, the scale's own stable flag, its unit."""

    grams: float
    stable: bool | None
    unit: str


class ScaleParseError(AudioVlaError, ValueError):
    """A line that carries no weight; ``reason`` is short enough to count by."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


def _grammar(pattern: str) -> Callable[[str], re.Match[str] | None]:
    """A whole-line matcher in which whitespace and digits mean ASCII ones only."""
    return re.compile(pattern, re.ASCII).fullmatch


def _to_grams(match: re.Match[str]) -> tuple[float, str]:
    """The matched value and unit -> ``(grams, unit)``; unknown units and weights too large
    for a float are rejected."""
    unit = match["unit"].lower()
    if unit not in GRAMS_PER_UNIT:
        raise ScaleParseError(f"unknown unit {match['unit']!r}")
    grams = float(match["value"].replace(" ", "")) * GRAMS_PER_UNIT[unit]
    if not math.isfinite(grams):
        raise ScaleParseError("weight out of range")
    return grams, unit


_STATUS = _grammar(rf"(?P<status>[A-Z]{{2}}),(?:(?P<mode>[A-Z]{{2}}),)?\s*{_NUMBER}\s*{_UNIT}")
_STATUS_STABLE = {"ST": True, "US": False}
_STATUS_REJECTED = {"OL": "overload", "QT": "counting mode, not a weight"}


def parse_status(line: str) -> RawReading:
    """``ST,GS,+  5.00 g`` / ``US,NT,-0.25 kg`` / ``ST,+00005.00  g`` (A&D, CAS, and many OEM
    scales): status ST stable or US unstable, optional GS (gross) / NT (net) field."""
    match = _STATUS(line)
    if match is None:
        status = line[:2]
        raise ScaleParseError(_STATUS_REJECTED.get(status, "malformed"))
    status = match["status"]
    if status not in _STATUS_STABLE:
        raise ScaleParseError(_STATUS_REJECTED.get(status, f"unknown status {status!r}"))
    grams, unit = _to_grams(match)
    return RawReading(grams, _STATUS_STABLE[status], unit)


def _write_status(value: float, decimals: int, stable: bool, unit: str) -> str:
    sign = "-" if value < 0 else "+"
    return f"{'ST' if stable else 'US'},GS,{sign}{abs(value):6.{decimals}f} {unit}"


_PLAIN = _grammar(rf"\s*{_NUMBER}\s*{_UNIT}\s*(?P<unstable>\?)?")


def parse_plain(line: str) -> RawReading:
    """``+0005.00 g`` / ``   5.00 g`` / ``0.012 kg ?``: a signed number and a unit; a trailing
    ``?`` (Ohaus and others) marks an unstable reading, otherwise stability is not reported."""
    match = _PLAIN(line)
    if match is None:
        raise ScaleParseError("malformed")
    grams, unit = _to_grams(match)
    return RawReading(grams, False if match["unstable"] else None, unit)


def _write_plain(value: float, decimals: int, stable: bool, unit: str) -> str:
    return f"{value:+0{6 + decimals}.{decimals}f} {unit}{'' if stable else ' ?'}"


_SICS = _grammar(rf"S\s+(?P<flag>[SD])\s+{_NUMBER}\s+{_UNIT}")
_SICS_REJECTED = {"I": "scale busy", "+": "overload", "-": "underload"}


def parse_sics(line: str) -> RawReading:
    """Mettler Toledo MT-SICS: ``S S      5.00 g`` stable, ``S D      5.02 g`` dynamic; ``S I``
    busy, ``S +`` / ``S -`` overload / underload, ``ES``/``ET``/``EL`` command errors."""
    match = _SICS(line)
    if match is None:
        parts = line.split()
        if len(parts) == 2 and parts[0] == "S":
            raise ScaleParseError(_SICS_REJECTED.get(parts[1], "malformed"))
        if parts and parts[0] in ("ES", "ET", "EL"):
            raise ScaleParseError(f"error response {parts[0]}")
        raise ScaleParseError("malformed")
    grams, unit = _to_grams(match)
    return RawReading(grams, match["flag"] == "S", unit)


def _write_sics(value: float, decimals: int, stable: bool, unit: str) -> str:
    return f"S {'S' if stable else 'D'} {value:9.{decimals}f} {unit}"


@dataclass(frozen=True)
class ScaleFormat:
    """A line format: its parser, and its writer ``(value in unit, decimals, stable, unit)``."""

    name: str
    example: str
    parse: Callable[[str], RawReading]
    write: Callable[[float, int, bool, str], str]


FORMATS: dict[str, ScaleFormat] = {
    f.name: f
    for f in (
        ScaleFormat("status", "ST,GS,+  5.00 g", parse_status, _write_status),
        ScaleFormat("plain", "+0005.00 g", parse_plain, _write_plain),
        ScaleFormat("sics", "S S      5.00 g", parse_sics, _write_sics),
    )
}


def get_format(name: str) -> ScaleFormat:
    if name not in FORMATS:
        known = ", ".join(f"{f.name} ({f.example!r})" for f in FORMATS.values())
        raise ConfigError(f"unknown scale format {name!r}; known: {known}")
    return FORMATS[name]


def format_line(name: str, grams: float, stable: bool, unit: str = "g", decimals: int = 2) -> str:
    """The line a scale in format ``name`` prints for ``grams``, shown in ``unit`` with
    ``decimals`` decimals (``plain`` can only say "unstable": a stable reading has no mark)."""
    fmt, key = get_format(name), unit.lower()
    if key not in GRAMS_PER_UNIT:
        raise ConfigError(f"unknown unit {unit!r}; known: {', '.join(GRAMS_PER_UNIT)}")
    if not math.isfinite(grams) or decimals < 0:
        raise ConfigError(f"a scale line needs a finite weight and decimals >= 0, got "
                          f"{grams} g with {decimals} decimals")
    return fmt.write(grams / GRAMS_PER_UNIT[key], decimals, stable, key)
