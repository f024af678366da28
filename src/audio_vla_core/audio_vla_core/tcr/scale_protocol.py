"""Lines of the usual lab-scale serial outputs -> weight in grams and the scale's stable flag.

Scales in continuous-output mode print one line per reading. The formats differ in how they
say "settled": a status field (``ST``/``US``), MT-SICS's ``S``/``D`` flag, a trailing ``?``,
or not at all (``stable`` is then None and the reader decides from the readings themselves).
A line that is not a weight (overload, busy, counting mode, garbage from a wrong baud rate)
raises :class:`ScaleParseError` with a short reason that the reader counts.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass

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

_NUMBER = r"(?P<value>[+-]?\s*(?:\d+\.?\d*|\.\d+))"
_UNIT = r"(?P<unit>[A-Za-z]+)"


@dataclass(frozen=True)
class RawReading:
    """One parsed line: the weight in grams, the scale's own stable flag, its unit."""

    grams: float
    stable: bool | None
    unit: str


class ScaleParseError(ValueError):
    """A line that carries no weight; ``reason`` is short enough to count by."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


def to_grams(value: str, unit: str) -> tuple[float, str]:
    """``("+ 0.150", "kg")`` -> ``(150.0, "kg")``; unknown units are rejected."""
    key = unit.lower()
    if key not in GRAMS_PER_UNIT:
        raise ScaleParseError(f"unknown unit {unit!r}")
    return float(value.replace(" ", "")) * GRAMS_PER_UNIT[key], key


_STATUS = re.compile(rf"^(?P<status>[A-Z]{{2}}),(?:(?P<mode>[A-Z]{{2}}),)?\s*{_NUMBER}\s*{_UNIT}$")
_STATUS_STABLE = {"ST": True, "US": False}
_STATUS_REJECTED = {"OL": "overload", "QT": "counting mode, not a weight"}


def parse_status(line: str) -> RawReading:
    """``ST,GS,+  5.00 g`` / ``US,NT,-0.25 kg`` / ``ST,+00005.00  g`` (A&D, CAS, and many OEM
    scales): status ST stable or US unstable, optional GS (gross) / NT (net) field."""
    match = _STATUS.match(line)
    if match is None:
        status = line[:2]
        raise ScaleParseError(_STATUS_REJECTED.get(status, "malformed"))
    status = match["status"]
    if status not in _STATUS_STABLE:
        raise ScaleParseError(_STATUS_REJECTED.get(status, f"unknown status {status!r}"))
    grams, unit = to_grams(match["value"], match["unit"])
    return RawReading(grams, _STATUS_STABLE[status], unit)


_PLAIN = re.compile(rf"^{_NUMBER}\s*{_UNIT}\s*(?P<unstable>\?)?$")


def parse_plain(line: str) -> RawReading:
    """``+0005.00 g`` / ``   5.00 g`` / ``0.012 kg ?``: a signed number and a unit; a trailing
    ``?`` (Ohaus and others) marks an unstable reading, otherwise stability is not reported."""
    match = _PLAIN.match(line)
    if match is None:
        raise ScaleParseError("malformed")
    grams, unit = to_grams(match["value"], match["unit"])
    return RawReading(grams, False if match["unstable"] else None, unit)


_SICS = re.compile(rf"^S\s+(?P<flag>[SD])\s+{_NUMBER}\s+{_UNIT}$")
_SICS_REJECTED = {"I": "scale busy", "+": "overload", "-": "underload"}


def parse_sics(line: str) -> RawReading:
    """Mettler Toledo MT-SICS: ``S S      5.00 g`` stable, ``S D      5.02 g`` dynamic; ``S I``
    busy, ``S +`` / ``S -`` overload / underload, ``ES``/``ET``/``EL`` command errors."""
    match = _SICS.match(line)
    if match is None:
        parts = line.split()
        if len(parts) == 2 and parts[0] == "S":
            raise ScaleParseError(_SICS_REJECTED.get(parts[1], "malformed"))
        if parts and parts[0] in ("ES", "ET", "EL"):
            raise ScaleParseError(f"error response {parts[0]}")
        raise ScaleParseError("malformed")
    grams, unit = to_grams(match["value"], match["unit"])
    return RawReading(grams, match["flag"] == "S", unit)


@dataclass(frozen=True)
class ScaleFormat:
    name: str
    example: str
    parse: Callable[[str], RawReading]


FORMATS: dict[str, ScaleFormat] = {
    f.name: f
    for f in (
        ScaleFormat("status", "ST,GS,+  5.00 g", parse_status),
        ScaleFormat("plain", "+0005.00 g", parse_plain),
        ScaleFormat("sics", "S S      5.00 g", parse_sics),
    )
}


def get_format(name: str) -> ScaleFormat:
    if name not in FORMATS:
        known = ", ".join(f"{f.name} ({f.example!r})" for f in FORMATS.values())
        raise ValueError(f"unknown scale format {name!r}; known: {known}")
    return FORMATS[name]
