"""Properties of every scale line format: any text parses to a finite reading or is rejected
with ScaleParseError, and what format_line writes parses back to the same reading."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from audio_vla_core.tcr.scale_protocol import (
    FORMATS,
    GRAMS_PER_UNIT,
    RawReading,
    ScaleParseError,
    format_line,
)

NAMES = sorted(FORMATS)
# Characters that sit close to the grammars: ASCII and Unicode whitespace and digits, signs,
# separators, flags, unit letters, NUL and DEL.
NEAR = "STUGDNOLQI,+-.? \t\x0b\x0c\r\n\x00\x7f0123456789kglbozt\u00a0\u2003\u0665\uff15\u00b5"


def _mutated(line: str, edits: list[tuple[int, str]]) -> str:
    for position, text in edits:
        at = position % (len(line) + 1)
        line = line[:at] + text + line[at + 1 :]
    return line


valid_lines = st.builds(
    format_line,
    st.sampled_from(NAMES),
    st.floats(-1e6, 1e6),
    st.booleans(),
    st.sampled_from(sorted(GRAMS_PER_UNIT)),
    st.integers(0, 4),
)
texts = st.one_of(
    st.text(),
    st.binary().map(lambda b: b.decode("latin-1")),
    st.binary().map(lambda b: b.decode("utf-8", "replace")),
    st.text(alphabet=NEAR, max_size=40),
    st.builds(_mutated, valid_lines,
              st.lists(st.tuples(st.integers(0, 40), st.text(alphabet=NEAR, max_size=3)),
                       min_size=1, max_size=3)),
    valid_lines,  # also those of the other formats (a wrong ``format`` parameter)
    st.builds(lambda pad, digits, unit: f"{pad}{'9' * digits} {unit}",
              st.sampled_from(["ST,GS,+", "S S ", "", "-"]), st.integers(300, 420),
              st.sampled_from(["g", "kg", "mg"])),
)


def _parsed_or_rejected(name: str, line: str) -> RawReading | None:
    try:
        return FORMATS[name].parse(line)
    except ScaleParseError as e:
        assert e.reason
        return None


@pytest.mark.parametrize("name", NAMES)
@settings(max_examples=100)
@given(line=texts)
def test_any_text_is_a_finite_reading_or_a_parse_error(name: str, line: str) -> None:
    reading = _parsed_or_rejected(name, line)
    if reading is not None:
        assert math.isfinite(reading.grams)
        assert reading.unit in GRAMS_PER_UNIT
        assert reading.stable in ((None, False) if name == "plain" else (True, False))
        assert line.isascii()


@given(
    name=st.sampled_from(NAMES),
    grams=st.floats(-1e6, 1e6),
    stable=st.booleans(),
    unit=st.sampled_from(sorted(GRAMS_PER_UNIT)),
    decimals=st.integers(0, 4),
)
def test_a_written_line_reads_back_within_its_printed_precision(
    name: str, grams: float, stable: bool, unit: str, decimals: int
) -> None:
    reading = FORMATS[name].parse(format_line(name, grams, stable, unit, decimals))
    half_step = 0.5 * 10**-decimals * GRAMS_PER_UNIT[unit]
    assert abs(reading.grams - grams) <= half_step * (1 + 1e-9) + 1e-12 * abs(grams)
    assert reading.unit == unit
    # plain marks only unstable readings; a settled one says nothing
    expected = (None if stable else False) if name == "plain" else stable
    assert reading.stable is expected
