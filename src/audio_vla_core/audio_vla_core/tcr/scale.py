"""A food scale on a serial port: lines -> tared, stability-flagged readings, across unplugs.

The reader owns the port: it opens it, splits the byte stream into lines (CR, LF or CRLF),
parses each with the configured format, decides stability (the scale's own flag, or for formats
without one, readings that stayed within a tolerance over a window), subtracts the software tare,
and hands each reading to a callback. A port that fails (USB unplugged, pty closed) or goes
silent is closed and reopened with back-off; the counters and ``state`` say what happened, so a
node or the CLI can report it.
"""

from __future__ import annotations

import logging
import re
import threading
import time
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import serial

from audio_vla_core import validation
from audio_vla_core.errors import AudioVlaError
from audio_vla_core.resource import Resource
from audio_vla_core.tcr.scale_protocol import ScaleFormat, ScaleParseError, get_format

log = logging.getLogger(__name__)

PARITIES = {"N": serial.PARITY_NONE, "E": serial.PARITY_EVEN, "O": serial.PARITY_ODD}
_MAX_LINE = 256  # bytes without a line end: not a scale talking at this baud rate
_READ_TIMEOUT_S = 0.05
_MAX_READ_FAILURES = 3  # consecutive failed reads before the port counts as lost
_READ_RETRY_S = 0.01
_REJECT_LOG_PERIOD_S = 5.0
_LINE_END = re.compile(rb"\r\n|\r|\n")
_OVERLONG = f"no line end in {_MAX_LINE} bytes (wrong baud rate?)"
_MAX_BAUD = 4_000_000  # the fastest USB-serial adapters
_MAX_GRAMS = 1e6  # a tonne: beyond any scale's capacity


class Log(Protocol):
    """What the reader logs through: a ``logging.Logger`` or a ROS node's logger."""

    def info(self, message: str) -> object: ...

    def warning(self, message: str) -> object: ...


class ScaleError(AudioVlaError):
    """The port cannot be opened, or a tare cannot be taken."""


@dataclass(frozen=True)
class ScaleConfig:
    """Serial settings and reading behaviour; also the ROS parameters of ``scale_node``."""

    port: str = ""
    baud: int = 9600
    bytesize: int = 8
    parity: str = "N"
    stopbits: int = 1
    # Line format (see scale_protocol.FORMATS): status, plain or sics.
    format: str = "status"
    # For formats without a stable flag: stable once the readings of the last stable_window
    # seconds all lie within stable_tolerance_grams.
    stable_window: float = 0.5
    stable_tolerance_grams: float = 0.05
    # No line for this long: the scale is treated as gone and the port is reopened.
    stall_timeout: float = 2.0
    reopen_backoff_max: float = 5.0
    frame_id: str = "scale"
    diagnostics_period: float = 1.0

    def __post_init__(self) -> None:
        if not self.port:
            raise ValueError("parameter 'port' is empty: give the scale's serial device")
        get_format(self.format)
        if self.parity not in PARITIES:
            raise ValueError(f"parity must be one of {', '.join(PARITIES)}, got {self.parity!r}")
        if self.bytesize not in (7, 8) or self.stopbits not in (1, 2) or self.baud <= 0:
            raise ValueError("baud must be > 0, bytesize 7 or 8, stopbits 1 or 2")
        validation.check_positive("baud", self.baud, _MAX_BAUD)
        validation.check_period("stable_window", self.stable_window)
        validation.check_range("stable_tolerance_grams", self.stable_tolerance_grams, 0,
                               _MAX_GRAMS)
        validation.check_range("stall_timeout", self.stall_timeout, _READ_TIMEOUT_S,
                               validation.MAX_SECONDS, low_open=True)
        validation.check_period("reopen_backoff_max", self.reopen_backoff_max)
        validation.check_name("frame_id", self.frame_id)
        validation.check_period("diagnostics_period", self.diagnostics_period)


@dataclass(frozen=True)
class ScaleSample:
    """One reading: grams after the tare, whether it is settled, the unit the scale used."""

    grams: float
    stable: bool
    unit: str
    time: float  # monotonic seconds at the line's end


def _reason(error: Exception) -> str:
    """The OS's own words: pyserial wraps the OSError in a message that repeats the port."""
    cause = error.__cause__ or error.__context__
    if isinstance(cause, OSError) and cause.strerror:
        return cause.strerror
    return str(error)


class LineSplitter:
    """Bytes in, complete stripped text lines out; an overlong line is dropped and counted."""

    def __init__(self) -> None:
        self._buffer = b""
        self.overlong = 0

    def feed(self, data: bytes) -> list[str]:
        parts = _LINE_END.split(self._buffer + data)
        self._buffer = parts.pop()
        if len(self._buffer) > _MAX_LINE:
            self._buffer = b""
            self.overlong += 1
        lines = [p.decode("ascii", "replace").strip() for p in parts if len(p) <= _MAX_LINE]
        self.overlong += len(parts) - len(lines)
        return [line for line in lines if line]

    def reset(self) -> None:
        self._buffer = b""


class StabilityDetector:
    """Settled = the readings of the last ``window`` seconds span at most ``tolerance`` grams
    and cover the whole window (a reading right after a jump is never stable)."""

    def __init__(self, window: float, tolerance: float) -> None:
        self.window = window
        self.tolerance = tolerance
        self._recent: deque[tuple[float, float]] = deque()

    def update(self, t: float, grams: float) -> bool:
        self._recent.append((t, grams))
        while self._recent[0][0] < t - self.window:
            self._recent.popleft()
        values = [g for _, g in self._recent]
        covered = t - self._recent[0][0] >= 0.8 * self.window
        return covered and max(values) - min(values) <= self.tolerance

    def reset(self) -> None:
        self._recent.clear()


@dataclass
class ScaleCounters:
    lines: int = 0
    readings: int = 0
    rejected: int = 0
    reasons: Counter[str] = field(default_factory=Counter)  # rejected lines by reason
    disconnects: int = 0
    reconnects: int = 0
    last_rejection: str = ""
    last_loss: str = ""


class ScaleReader(Resource):
    """Reads the scale on its own thread (``run``) and calls ``on_sample`` for every reading."""

    def __init__(
        self,
        config: ScaleConfig,
        on_sample: Callable[[ScaleSample], None],
        logger: Log = log,
    ) -> None:
        self.config = config
        self.format: ScaleFormat = get_format(config.format)
        self.on_sample = on_sample
        self.log = logger
        self.counters = ScaleCounters()
        self.state = "closed"
        self.error = ""
        self.tare_grams = 0.0
        self._port: serial.Serial | None = None
        self._lines = LineSplitter()
        self._stability = StabilityDetector(config.stable_window, config.stable_tolerance_grams)
        self._skip_first = True
        self._read_failures = 0
        self._last_line = 0.0
        self._last_stable: ScaleSample | None = None
        self._rejected_since_log = 0
        self._last_reject_log = -_REJECT_LOG_PERIOD_S
        self._tare_lock = threading.Lock()  # tare() runs on the caller's thread

    @property
    def description(self) -> str:
        c = self.config
        return f"{c.port} ({c.baud} {c.bytesize}{c.parity}{c.stopbits}, {c.format})"

    def open(self) -> None:
        """Open the port; :class:`ScaleError` with the OS's reason if it cannot be opened."""
        c = self.config
        try:
            self._port = serial.Serial(
                c.port, c.baud, bytesize=c.bytesize, parity=PARITIES[c.parity],
                stopbits=c.stopbits, timeout=_READ_TIMEOUT_S,
            )
            self._port.reset_input_buffer()  # lines queued while nobody read are stale
        except (serial.SerialException, OSError, ValueError) as e:
            self.close()
            raise ScaleError(f"cannot open scale port {c.port}: {_reason(e)}") from e
        self._lines.reset()
        self._stability.reset()
        self._skip_first = True  # the first line may have started before the port was open
        self._read_failures = 0
        self._last_line = time.monotonic()
        self.state, self.error = "reading", ""

    def close(self) -> None:
        """Close the port (safe to call twice)."""
        if self._port is not None:
            try:
                self._port.close()
            except (serial.SerialException, OSError):
                pass
            self._port = None
        self.state = "closed"

    def run(self, stop: threading.Event) -> None:
        """Read until ``stop`` is set; device trouble is logged and retried, never raised."""
        backoff = 0.5
        while not stop.is_set():
            if self._port is None:
                try:
                    self.open()
                except ScaleError as e:
                    self.state, self.error = "disconnected", str(e)
                    stop.wait(backoff)
                    backoff = min(2 * backoff, self.config.reopen_backoff_max)
                    continue
                backoff = 0.5
                if self.counters.disconnects:
                    self.counters.reconnects += 1
                    self.log.info(f"reconnected to {self.description}")
            self.poll()

    def poll(self) -> None:
        """One read of whatever the port has (up to the read timeout)."""
        assert self._port is not None
        try:
            data = self._port.read(max(1, self._port.in_waiting))
        except (serial.SerialException, OSError) as e:
            # An unplugged port fails every read; a busy machine can make one read come back
            # empty after the port said it had data, which pyserial reports the same way.
            self._read_failures += 1
            if self._read_failures >= _MAX_READ_FAILURES:
                self._lost(f"read failed: {e}")
            else:
                time.sleep(_READ_RETRY_S)
            return
        self._read_failures = 0
        now = time.monotonic()
        if not data:
            if now - self._last_line > self.config.stall_timeout:
                self._lost(f"no data for {now - self._last_line:.1f} s")
            return
        overlong = self._lines.overlong
        for line in self._lines.feed(data):
            self._last_line = now
            self._line(line, now)
        if self._lines.overlong > overlong:
            self._reject(f"{data[:12]!r}...", _OVERLONG, now)

    def _lost(self, reason: str) -> None:
        self.close()
        self.counters.disconnects += 1
        self.counters.last_loss = reason
        self.state, self.error = "disconnected", f"{self.config.port}: {reason}"
        self.log.warning(f"scale lost ({self.error}); reopening with back-off")

    def _line(self, line: str, now: float) -> None:
        if self._skip_first:
            self._skip_first = False
            return
        self.counters.lines += 1
        try:
            raw = self.format.parse(line)
        except ScaleParseError as e:
            self._reject(line, e.reason, now)
            return
        steady = self._stability.update(now, raw.grams)
        stable = steady if raw.stable is None else raw.stable
        with self._tare_lock:
            sample = ScaleSample(raw.grams - self.tare_grams, stable, raw.unit, now)
            if stable:
                self._last_stable = sample
        self.counters.readings += 1
        self.on_sample(sample)

    def _reject(self, line: str, reason: str, now: float) -> None:
        self.counters.rejected += 1
        self.counters.reasons[reason] += 1
        self.counters.last_rejection = f"{line[:40]!r}: {reason}"
        self._rejected_since_log += 1
        if now - self._last_reject_log >= _REJECT_LOG_PERIOD_S:
            self.log.warning(
                f"rejected {self._rejected_since_log} line(s) from {self.config.port}, "
                f"last {self.counters.last_rejection} (format {self.config.format})"
            )
            self._rejected_since_log, self._last_reject_log = 0, now

    def tare(self, max_age: float = 1.0) -> float:
        """Zero on the latest settled reading (software tare); returns the new tare in grams."""
        with self._tare_lock:
            last = self._last_stable
            if last is None or time.monotonic() - last.time > max_age:
                raise ScaleError(
                    f"no settled reading in the last {max_age:.1f} s; tare needs a still scale"
                )
            self.tare_grams += last.grams
            self._last_stable = None
            return self.tare_grams
