"""Scale line formats: weights, units and stable flags parsed exactly; non-weights rejected."""

from __future__ import annotations

import pytest

from audio_vla_core.tcr.scale_protocol import (
    FORMATS,
    GRAMS_PER_UNIT,
    RawReading,
    ScaleParseError,
    get_format,
)


@pytest.mark.parametrize(
    ("fmt", "line", "expected"),
    [
        ("status", "ST,GS,+  5.00 g", RawReading(5.0, True, "g")),
        ("status", "US,GS,+  5.02 g", RawReading(5.02, False, "g")),
        ("status", "ST,NT,-  0.25 kg", RawReading(-250.0, True, "kg")),
        ("status", "ST,+00005.00  g", RawReading(5.0, True, "g")),  # A&D: no GS/NT field
        ("status", "US,GS,+ 0.1764 oz", RawReading(0.1764 * 28.349523125, False, "oz")),
        ("status", "ST,GS,+123.4 G", RawReading(123.4, True, "g")),
        ("plain", "+0005.00 g", RawReading(5.0, None, "g")),
        ("plain", "   12.5g", RawReading(12.5, None, "g")),
        ("plain", "-0.012 kg ?", RawReading(-12.0, False, "kg")),
        ("plain", "0.50 lb", RawReading(0.5 * 453.59237, None, "lb")),
        ("plain", ".5 ct", RawReading(0.1, None, "ct")),
        ("sics", "S S      5.00 g", RawReading(5.0, True, "g")),
        ("sics", "S D     -1.234 kg", RawReading(-1234.0, False, "kg")),
    ],
)
def test_weights_units_and_stability(fmt: str, line: str, expected: RawReading) -> None:
    got = FORMATS[fmt].parse(line)
    assert got.grams == pytest.approx(expected.grams, abs=1e-9)
    assert (got.stable, got.unit) == (expected.stable, expected.unit)


@pytest.mark.parametrize(
    ("fmt", "line", "reason"),
    [
        ("status", "OL,GS,+9999.99 g", "overload"),
        ("status", "OL,GS,", "overload"),
        ("status", "QT,+00012 PC", "counting mode, not a weight"),
        ("status", "XX,GS,+5.00 g", "unknown status 'XX'"),
        ("status", "ST,GS,+5.0.0 g", "malformed"),
        ("status", "ST,GS,+5.00 pcs", "unknown unit 'pcs'"),
        ("status", "+0005.00 g", "malformed"),
        ("plain", "ST,GS,+  5.00 g", "malformed"),
        ("plain", "\x00\xff\x13garbage", "malformed"),
        ("plain", "5.00", "malformed"),
        ("sics", "S I", "scale busy"),
        ("sics", "S +", "overload"),
        ("sics", "S -", "underload"),
        ("sics", "ES", "error response ES"),
        ("sics", "S S 5.00", "malformed"),
    ],
)
def test_non_weights_are_rejected_with_a_reason(fmt: str, line: str, reason: str) -> None:
    with pytest.raises(ScaleParseError) as caught:
        FORMATS[fmt].parse(line)
    assert caught.value.reason == reason


def test_every_format_parses_its_own_example() -> None:
    for fmt in FORMATS.values():
        assert fmt.parse(fmt.example).grams == pytest.approx(5.0)


def test_unknown_format_lists_the_known_ones() -> None:
    with pytest.raises(ValueError, match=r"unknown scale format 'mettler'; known: status .*sics"):
        get_format("mettler")


def test_the_usual_units_convert_to_grams() -> None:
    assert GRAMS_PER_UNIT["kg"] == 1000.0
    assert GRAMS_PER_UNIT["oz"] == pytest.approx(28.3495, abs=1e-4)
    assert GRAMS_PER_UNIT["mg"] == 0.001
