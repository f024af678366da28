"""ScaleReader over real pseudo-terminals with pyserial: formats, stability, noise, tare,
unplug and reconnect, a silent scale."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator

import pytest
import serial

from audio_vla_core.cli.main import main
from audio_vla_core.tcr.scale import (
    LineSplitter,
    ScaleConfig,
    ScaleError,
    ScaleReader,
    ScaleSample,
    StabilityDetector,
)
from support.processes import wait_for


class Running:
    """A reader on its own thread, collecting samples."""

    def __init__(self, config: ScaleConfig) -> None:
        self.samples: list[ScaleSample] = []
        self.reader = ScaleReader(config, self.samples.append)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.reader.run, args=(self.stop,), daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=2)
        self.reader.close()


@pytest.fixture
def read() -> Iterator[Callable[..., Running]]:
    started: list[Running] = []

    def start(port: str, **overrides) -> Running:
        started.append(Running(ScaleConfig(port=port, **overrides)))
        return started[-1]

    yield start
    for r in started:
        r.close()


# Four lines per cycle in each format: settled, unsettled, not a weight, settled in another unit.
CYCLES = {
    "status": ["ST,GS,+  5.00 g", "US,GS,+  5.40 g", "OL,GS,+9999.9 g", "ST,NT,-0.0025 kg"],
    "sics": ["S S      5.00 g", "S D      5.40 g", "S I", "S S    -0.0025 kg"],
    "plain": ["+0005.00 g", "0.0054 kg ?", "#%&*", "-2.50 g"],
}
EXPECTED = {
    "status": {(5.0, True), (5.4, False), (-2.5, True)},
    "sics": {(5.0, True), (5.4, False), (-2.5, True)},
    # plain: stability is unknown except for '?', and these values never settle.
    "plain": {(5.0, False), (5.4, False), (-2.5, False)},
}


@pytest.mark.parametrize("fmt", sorted(CYCLES))
def test_each_format_through_a_pty(fmt, pty_scale, read) -> None:
    cycle = CYCLES[fmt]
    scale = pty_scale(lambda n: cycle[n % 4], rate_hz=50)
    r = read(str(scale.path), format=fmt)
    wait_for(lambda: len(r.samples) >= 30, 5, f"30 {fmt} readings")
    seen = {(round(s.grams, 6), s.stable) for s in r.samples}
    assert seen == EXPECTED[fmt]
    assert {s.unit for s in r.samples} == {"g", "kg"}
    c = r.reader.counters
    assert c.readings == len(r.samples)
    assert abs(c.rejected - c.lines / 4) <= 1 and c.rejected >= 7
    assert cycle[2][:10] in c.last_rejection


def test_plain_readings_settle_after_a_still_window(pty_scale, read) -> None:
    """No stable flag: settled once the last 0.5 s stayed within 0.05 g (jitter of +-0.01 g)."""

    def line(n: int) -> str:
        jitter = 0.01 * (-1) ** n
        if n < 40:
            return f"{100.0 + jitter:+09.2f} g"
        if n < 50:
            return f"{100.0 - 0.5 * (n - 40):+09.2f} g"  # a scoop being lifted out
        return f"{95.0 + jitter:+09.2f} g"

    scale = pty_scale(line, rate_hz=25)
    r = read(str(scale.path), format="plain")
    wait_for(lambda: scale.sent > 90, 8, "90 lines")
    settled = [s.grams for s in r.samples if s.stable]
    assert settled and all(abs(g - 100) <= 0.011 or abs(g - 95) <= 0.011 for g in settled)
    moving = [s for s in r.samples if 95.5 <= s.grams <= 99.5]
    assert moving and not any(s.stable for s in moving)
    first_95 = next(i for i, s in enumerate(r.samples) if abs(s.grams - 95) < 0.02)
    # right after the change the window still holds moving readings: not yet settled
    assert not r.samples[first_95].stable
    assert r.samples[-1].stable and r.samples[-1].grams == pytest.approx(95.0, abs=0.011)


def test_noise_on_the_line_is_counted_not_parsed(pty_scale, read) -> None:
    def line(n: int) -> str:
        return "ST,GS,+  5.00 g" if n % 5 else "ST,GS,+  5.\x00\x9b0 g"

    scale = pty_scale(line, rate_hz=50)
    scale.terminator = b"\r"  # some scales end lines with CR alone
    r = read(str(scale.path))
    wait_for(lambda: len(r.samples) >= 20, 5, "20 readings")
    wait_for(lambda: "malformed" in r.reader.counters.last_rejection, 2, "a corrupt line")
    scale.send("\xff" * 300)  # a wrong baud rate: bytes with no line end
    reasons = r.reader.counters.reasons
    wait_for(lambda: reasons["no line end in 256 bytes (wrong baud rate?)"] == 1, 2,
             "the overlong line to be rejected")
    wait_for(lambda: len(r.samples) >= 40, 5, "40 readings after the junk")
    assert {s.grams for s in r.samples} == {5.0}
    assert reasons["malformed"] >= 5 and r.reader.counters.rejected == sum(reasons.values())


def test_a_rejected_line_is_counted_and_logged_and_reading_goes_on(pty_scale, read,
                                                                   caplog) -> None:
    """Whitespace after the sign once raised ValueError out of the parser, which ended the
    reader's thread; now such a line is one counted rejection and the next line is read."""
    rejected = ["ST,GS,+\t5.00 g", "ST,GS,-\x0b0.25 kg"]
    script = iter(["ST,GS,+  1.00 g", *rejected])  # the first line after an open is dropped
    started = threading.Event()
    scale = pty_scale(lambda n: next(script, "ST,GS,+  7.25 g") if started.is_set() else None,
                      rate_hz=50)
    r = read(str(scale.path))
    wait_for(lambda: r.reader.state == "reading", 5, "the port to be open")
    started.set()
    wait_for(lambda: len(r.samples) >= 3, 5, "readings after the rejected lines")
    c = r.reader.counters
    assert (c.rejected, dict(c.reasons)) == (2, {"malformed": 2})
    assert c.last_rejection == f"{rejected[1]!r}: malformed"
    assert {(s.grams, s.stable) for s in r.samples} == {(7.25, True)}
    assert r.thread.is_alive()
    (warning,) = [rec.getMessage() for rec in caplog.records if rec.levelname == "WARNING"]
    assert warning.startswith(f"rejected 1 line(s) from {scale.path}, last {rejected[0]!r}: "
                              "malformed (format status)")


def test_tare_zeroes_on_the_settled_weight(pty_scale, read) -> None:
    weight = {"line": "ST,GS,+ 100.00 g"}
    scale = pty_scale(lambda n: weight["line"], rate_hz=50)
    r = read(str(scale.path))
    wait_for(lambda: r.samples, 5, "a reading")
    assert r.reader.tare() == pytest.approx(100.0)
    wait_for(lambda: abs(r.samples[-1].grams) < 1e-9, 2, "tared readings")
    weight["line"] = "US,GS,+ 103.00 g"
    wait_for(lambda: r.samples[-1].grams == pytest.approx(3.0), 2, "unsettled 3 g")
    time.sleep(0.3)  # the last settled reading is now older than the tare accepts
    with pytest.raises(ScaleError, match="no settled reading in the last 0.2 s"):
        r.reader.tare(max_age=0.2)
    assert r.reader.tare_grams == pytest.approx(100.0)


def test_unplug_is_reported_and_the_port_reopened(pty_scale, read) -> None:
    scale = pty_scale(lambda n: "ST,GS,+  5.00 g", rate_hz=50)
    r = read(str(scale.path), reopen_backoff_max=0.5)
    wait_for(lambda: len(r.samples) >= 5, 5, "readings")
    scale.unplug()
    wait_for(lambda: r.reader.state == "disconnected", 2, "the loss to be noticed")
    assert r.reader.counters.last_loss.startswith("read failed")
    assert r.reader.counters.disconnects == 1
    wait_for(lambda: "No such file" in r.reader.error, 3, "failed reopen attempts")
    count = len(r.samples)
    scale.plug()
    wait_for(lambda: len(r.samples) > count + 5, 5, "readings after re-plugging")
    assert r.reader.state == "reading" and r.reader.counters.reconnects == 1


def test_a_single_failed_read_is_retried_not_taken_for_an_unplug(pty_scale, monkeypatch) -> None:
    """pyserial reports an empty read after select() said "readable" (seen on busy machines)
    exactly as it reports a hang-up; only repeated failures mean the port is gone."""
    scale = pty_scale(lambda n: "ST,GS,+  5.00 g", rate_hz=50)
    samples: list[ScaleSample] = []
    reader = ScaleReader(ScaleConfig(port=str(scale.path)), samples.append)
    reader.open()
    port_read = reader._port.read
    failures = iter([True, False, True, True, True])

    def flaky(size: int) -> bytes:
        if next(failures, False):
            raise serial.SerialException("device reports readiness to read but returned no data")
        return port_read(size)

    monkeypatch.setattr(reader._port, "read", flaky)
    reader.poll()
    reader.poll()
    assert reader.state == "reading" and reader.counters.disconnects == 0
    for _ in range(3):
        reader.poll()
    assert reader.state == "disconnected" and reader.counters.disconnects == 1
    reader.close()


def test_a_silent_scale_is_reopened_after_the_stall_timeout(pty_scale, read) -> None:
    talking = {"on": True}
    scale = pty_scale(lambda n: "ST,GS,+  5.00 g" if talking["on"] else None, rate_hz=50)
    r = read(str(scale.path), stall_timeout=0.4)
    wait_for(lambda: len(r.samples) >= 5, 5, "readings")
    talking["on"] = False
    wait_for(lambda: r.reader.counters.disconnects == 1, 3, "the stall to be noticed")
    assert r.reader.counters.last_loss.startswith("no data for 0.")
    talking["on"] = True
    wait_for(lambda: r.reader.counters.reconnects == 1 and r.reader.state == "reading", 5,
             "the port to be reopened")
    count = len(r.samples)
    wait_for(lambda: len(r.samples) > count + 5, 5, "readings after the stall")


def test_line_splitter_handles_every_line_end_and_partial_lines() -> None:
    splitter = LineSplitter()
    assert splitter.feed(b"a\r\nb\rc\nd") == ["a", "b", "c"]
    assert splitter.feed(b"e\r\n\r\n  \n") == ["de"]
    assert splitter.feed(b"x" * 300) == [] and splitter.overlong == 1
    assert splitter.feed(b"ok\n") == ["ok"]


def test_stability_detector_needs_a_full_still_window() -> None:
    detector = StabilityDetector(window=0.5, tolerance=0.05)
    assert [detector.update(t / 10, 10.0) for t in range(5)] == [False] * 4 + [True]
    assert not detector.update(0.5, 10.2)  # a jump: unsettled until a still window has passed
    assert [detector.update(0.5 + t / 10, 10.2) for t in range(1, 6)][-1]


def test_missing_port_is_one_clear_error() -> None:
    reader = ScaleReader(ScaleConfig(port="/dev/does-not-exist"), lambda s: None)
    with pytest.raises(ScaleError, match=r"cannot open scale port /dev/does-not-exist: No such"):
        reader.open()


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"port": ""}, "parameter 'port' is empty"),
        ({"format": "xx"}, "unknown scale format 'xx'"),
        ({"parity": "M"}, "parity must be one of N, E, O"),
        ({"bytesize": 6}, "bytesize 7 or 8"),
        ({"stable_window": 0.0}, "stable_window must be > 0"),
    ],
)
def test_config_errors_name_the_parameter(overrides, message) -> None:
    with pytest.raises(ValueError, match=message):
        ScaleConfig(**{"port": "/dev/ttyUSB0", **overrides})


@pytest.mark.parametrize(("duration", "shown"), [("nan", "nan"), ("inf", "inf"), ("0", "0.0")])
def test_scale_command_needs_a_finite_duration(capsys, duration, shown) -> None:
    assert main(["tcr", "scale", "--port", "/dev/ttyUSB0", f"--duration={duration}"]) == 2
    assert capsys.readouterr().err == (
        f"audio-vla tcr: error: --duration must be a finite number of seconds > 0, got {shown}\n")
