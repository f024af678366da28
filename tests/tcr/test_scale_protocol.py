"""Scale line formats: weights, units and stable flags parsed exactly; non-weights rejected."""

from __future__ import annotations

import time

import pytest

from audio_vla_core.errors import AudioVlaError, ConfigError
from audio_vla_core.tcr.scale_protocol import (
    FORMATS,
    GRAMS_PER_UNIT,
    RawReading,
    ScaleParseError,
    format_line,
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


HUGE = "9" * 400  # a finite decimal that no float holds
ARABIC_FIVE, FULLWIDTH_FIVE = "\u0665", "\uff15"  # digits to Python, noise to a scale


@pytest.mark.parametrize(
    ("fmt", "line", "reason"),
    [
        ("status", "ST,GS,+\t5.00 g", "malformed"),  # a sign is padded with spaces only
        ("status", "ST,GS,-\x0b0.25 kg", "malformed"),
        ("status", "ST,GS,+\x0c5 g", "malformed"),
        ("plain", "+\t5.00 g", "malformed"),
        ("sics", "S S  -\t5.00 g", "malformed"),
        ("status", f"ST,GS,+{HUGE} g", "weight out of range"),
        ("plain", f"{HUGE} kg", "weight out of range"),
        ("sics", f"S S {HUGE} g", "weight out of range"),
        ("plain", "1" + "0" * 306 + " kg", "weight out of range"),  # finite until converted
        ("status", f"ST,GS,+{ARABIC_FIVE}.00 g", "malformed"),
        ("plain", f"{FULLWIDTH_FIVE} g", "malformed"),
        ("sics", f"S S 5.{ARABIC_FIVE} g", "malformed"),
        ("plain", "5.00\u00a0g", "malformed"),  # a no-break space is not ASCII
        ("status", "ST,GS,+5.\x0000 g", "malformed"),
        ("plain", "5.00 g\x00", "malformed"),
        ("sics", "S\x00S 5.00 g", "malformed"),
        ("plain", "5_000 g", "malformed"),  # float() would take it
    ],
)
def test_lines_a_scale_never_sends_are_rejected(fmt: str, line: str, reason: str) -> None:
    with pytest.raises(ScaleParseError) as caught:
        FORMATS[fmt].parse(line)
    assert caught.value.reason == reason


@pytest.mark.parametrize(
    ("fmt", "line"),
    [
        ("status", "ST,GS," + " " * 20_000 + "x"),
        ("status", "ST,GS,+" + "5" * 20_000 + " 1"),
        ("plain", " " * 20_000 + "+" + " " * 20_000),
        ("plain", "5" * 20_000 + "." + "5" * 20_000 + " " * 20_000 + "!"),
        ("sics", "S S " + "5" * 20_000 + " " * 20_000),
    ],
)
def test_long_lines_are_rejected_in_linear_time(fmt: str, line: str) -> None:
    """A backtracking grammar takes minutes on these (quadratic in the run's length)."""
    start = time.perf_counter()
    with pytest.raises(ScaleParseError, match="malformed"):
        FORMATS[fmt].parse(line)
    assert time.perf_counter() - start < 1.0


def test_a_parse_error_is_a_project_error_and_a_value_error() -> None:
    with pytest.raises(AudioVlaError, match="malformed"):
        FORMATS["status"].parse("ST,GS,+\t5.00 g")
    with pytest.raises(ValueError, match="malformed"):
        FORMATS["status"].parse("ST,GS,+\t5.00 g")


@pytest.mark.parametrize("fmt", sorted(FORMATS))
def test_each_format_writes_its_own_example(fmt: str) -> None:
    assert format_line(fmt, 5.0, stable=True) == FORMATS[fmt].example


@pytest.mark.parametrize(
    ("fmt", "grams", "stable", "unit", "decimals", "line"),
    [
        ("status", -250.0, False, "kg", 3, "US,GS,- 0.250 kg"),
        ("plain", 12.5, False, "g", 1, "+0012.5 g ?"),
        ("plain", 12.5, True, "G", 0, "+00012 g"),
        ("sics", -1234.0, False, "kg", 3, "S D    -1.234 kg"),
    ],
)
def test_lines_are_written_as_the_scales_print_them(fmt, grams, stable, unit, decimals,
                                                    line) -> None:
    assert format_line(fmt, grams, stable, unit, decimals) == line


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("status", 5.0, True, "pcs"), "unknown unit 'pcs'; known: g, kg"),
        (("status", float("inf"), True), "finite weight and decimals >= 0, got inf g"),
        (("plain", float("nan"), True), "finite weight and decimals >= 0, got nan g"),
        (("sics", 5.0, True, "g", -1), "got 5.0 g with -1 decimals"),
        (("mettler", 5.0, True), "unknown scale format 'mettler'"),
    ],
)
def test_unwritable_lines_name_the_wrong_argument(args, message) -> None:
    with pytest.raises(ConfigError, match=message):
        format_line(*args)


def test_every_format_parses_its_own_example() -> None:
    for fmt in FORMATS.values():
        assert fmt.parse(fmt.example).grams == pytest.approx(5.0)


def test_unknown_format_lists_the_known_ones() -> None:
    with pytest.raises(ConfigError, match=r"unknown scale format 'mettler'; known: status .*sics"):
        get_format("mettler")


def test_the_usual_units_convert_to_grams() -> None:
    assert GRAMS_PER_UNIT["kg"] == 1000.0
    assert GRAMS_PER_UNIT["oz"] == pytest.approx(28.3495, abs=1e-4)
    assert GRAMS_PER_UNIT["mg"] == 0.001
