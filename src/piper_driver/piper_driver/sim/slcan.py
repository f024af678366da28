"""An SLCAN (Lawicel ASCII) device on a pseudo-terminal, so unmodified slcan clients can connect.

Protocol: commands and frames are ASCII lines ending in CR. ``tIIIL<data>`` / ``TIIIIIIIIL<data>``
carry standard / extended data frames (hex id, one-digit length, two hex digits per byte),
``r``/``R`` remote frames; the device answers ``z``/``Z`` CR to a transmitted frame, CR to a
command it accepted and BEL (0x07) to one it refused. ``O`` opens the channel (``L``
listen-only), ``C`` closes it, ``S0``-``S8`` set the bitrate (10 k .. 1 M) while closed, ``V``/
``N`` report version and serial number, ``F`` the status flags, ``Z0``/``Z1`` toggle 16-bit ms
timestamps. The device sends received frames as the same lines, only while the channel is open.

The pty's slave end is set raw and kept open by the server: otherwise the line discipline would
echo the device's own output back at it before a client configures the port.
"""
from __future__ import annotations

import logging
import os
import re
import select
import threading
import time
import tty
from collections import Counter, deque
from pathlib import Path

from piper_driver.errors import FrameValueError
from piper_driver.sim.link import GARBAGE, RawFrame
from piper_driver.stats import ThrottledLog

log = logging.getLogger(__name__)

CR, BEL = b"\r", b"\a"
BITRATES = {b"S0": 10_000, b"S1": 20_000, b"S2": 50_000, b"S3": 100_000, b"S4": 125_000,
            b"S5": 250_000, b"S6": 500_000, b"S7": 750_000, b"S8": 1_000_000, b"S9": 83_300}
VERSION = b"V1013"
SERIAL = b"NPSIM"
_MAX_PENDING = 64 * 1024  # bytes queued for a client that does not read before frames are dropped
_MAX_LINE = 64  # no command is longer (an extended frame with 8 bytes is 26 characters)
FRAME_COMMANDS = (b"t", b"T", b"r", b"R")
# bytes patterns match ASCII only; int() alone would also take signs, spaces and underscores
_HEX = re.compile(rb"[0-9A-Fa-f]+")
_LENGTH = re.compile(rb"[0-8]")
_BIT_TIMING = re.compile(rb"s[0-9A-Fa-f]{4}")  # sBTR0BTR1: custom bit timing
_ACCEPTED_UNUSED = re.compile(rb"[Mm][0-9A-Fa-f]{8}|X[01]")  # acceptance code/mask, auto-poll


def encode_frame(frame: RawFrame, timestamp_ms: int | None = None) -> bytes:
    """One frame as the line a device sends (CR-terminated)."""
    if len(frame.data) > 8 or not 0 <= frame.can_id < (1 << (29 if frame.extended else 11)):
        raise FrameValueError(f"SLCAN cannot carry id 0x{frame.can_id:X} with "
                              f"{len(frame.data)} bytes (extended={frame.extended})")
    if frame.extended:
        head = f"{'R' if frame.remote else 'T'}{frame.can_id:08X}{len(frame.data)}"
    else:
        head = f"{'r' if frame.remote else 't'}{frame.can_id:03X}{len(frame.data)}"
    body = "" if frame.remote else frame.data.hex().upper()
    stamp = "" if timestamp_ms is None else f"{timestamp_ms % 60000:04X}"
    return f"{head}{body}{stamp}".encode("ascii") + CR


def parse_frame(line: bytes) -> RawFrame:
    """A ``t``/``T``/``r``/``R`` command (without CR) -> frame; FrameValueError if malformed.

    Strictly Lawicel: 3 (standard) or 8 (extended) hex id digits, one length digit 0-8, then
    exactly two hex digits per data byte (none for a remote frame) and nothing else; a host's
    command never carries a timestamp.
    """
    kind = line[:1]
    if kind not in FRAME_COMMANDS:
        raise FrameValueError(f"not a frame command: {line[:24]!r}")
    extended, remote = kind in b"TR", kind in b"rR"
    digits = 8 if extended else 3
    if len(line) < 2 + digits:
        raise FrameValueError(f"truncated frame command {line!r}")
    ident, length, body = line[1:1 + digits], line[1 + digits:2 + digits], line[2 + digits:]
    shown = repr(line[:24])
    if not _HEX.fullmatch(ident):
        raise FrameValueError(f"bad id {ident!r} (want {digits} hex digits) in {shown}")
    if not _LENGTH.fullmatch(length):
        raise FrameValueError(f"bad length {length!r} (want a digit 0-8) in {shown}")
    if body and not _HEX.fullmatch(body):
        raise FrameValueError(f"bad data (not hex digits) in {shown}")
    can_id, dlc = int(ident, 16), int(length)
    if can_id >= (1 << (29 if extended else 11)):
        raise FrameValueError(f"id 0x{can_id:X} out of range for a {'29' if extended else '11'}"
                              f"-bit frame in {shown}")
    if remote:
        if body:
            raise FrameValueError(f"remote frame with data in {shown}")
        return RawFrame(can_id, bytes(dlc), extended, remote)
    if len(body) != 2 * dlc:
        raise FrameValueError(f"{dlc} data bytes announced, {len(body) / 2:g} given in {shown}")
    return RawFrame(can_id, bytes.fromhex(body.decode("ascii")), extended)


class SlcanServer:
    """The device end of the pty: a ``FrameLink`` for the simulator, symlinked at ``path``."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        if self.path.exists() and not self.path.is_symlink():
            raise FileExistsError(f"{self.path} exists and is not a symlink; refusing to replace")
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self._master, False)
        self.device = os.ttyname(self._slave)
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}")
        tmp.unlink(missing_ok=True)
        tmp.symlink_to(self.device)
        tmp.replace(self.path)  # atomic: a client never sees a half-made link
        self.channel_open = False
        self.bitrate: int | None = None
        self.timestamps = False
        self.counters: Counter[str] = Counter()
        self._rx = bytearray()
        self._frames: deque[RawFrame] = deque()
        self._out = bytearray()
        self._write_lock = threading.Lock()
        self._throttle = ThrottledLog(log)
        self._closed = False

    # --- FrameLink -------------------------------------------------------------------------------

    def send(self, frame: RawFrame) -> None:
        """Frame from the simulated bus to the client; dropped (counted) while closed or full."""
        if not self.channel_open:
            self.counters["tx_while_closed"] += 1
            return
        stamp = int(time.monotonic() * 1000) if self.timestamps else None
        self._write(encode_frame(frame, stamp), droppable=True)

    def recv(self, timeout: float) -> RawFrame | None:
        if not self._frames:
            self._read(timeout)
        return self._frames.popleft() if self._frames else None

    def send_garbage(self) -> None:
        if not self.channel_open:
            return
        for frame in GARBAGE:
            self.send(frame)
        self._write(b"tXYZ8GG\r", droppable=True)  # not even a frame

    def close(self) -> None:
        """Remove the symlink (if still ours) and close the pty; safe to call twice."""
        if self._closed:
            return
        self._closed = True
        try:
            if self.path.is_symlink() and os.readlink(self.path) == self.device:
                self.path.unlink()
        except OSError as e:
            log.warning("could not remove %s: %s", self.path, e)
        for fd in (self._master, self._slave):
            os.close(fd)

    def __enter__(self) -> SlcanServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- bytes -----------------------------------------------------------------------------------

    def _write(self, data: bytes, droppable: bool = False) -> None:
        """Queue ``data`` and write what the pty takes. The queue is flushed before a droppable
        frame is judged, so a client that stalled and reads again gets frames again."""
        with self._write_lock:
            self._flush()
            if droppable and len(self._out) > _MAX_PENDING:
                self.counters["tx_dropped"] += 1
                return
            self._out += data
            self._flush()

    def _flush(self) -> None:
        """Write what the pty takes; the caller holds ``_write_lock``."""
        if not self._out:
            return
        try:
            written = os.write(self._master, self._out)
        except BlockingIOError:
            written = 0
        except OSError as e:  # EIO: no client has the port open any more
            self.counters["tx_errors"] += 1
            log.debug("pty write: %s", e)
            written = len(self._out)
        del self._out[:written]

    def _read(self, timeout: float) -> None:
        ready, _, _ = select.select([self._master], [], [], timeout)
        if not ready:
            return
        try:
            chunk = os.read(self._master, 4096)
        except (BlockingIOError, OSError):
            time.sleep(timeout)  # EIO while no client holds the port: wait as asked, no spin
            return
        self._rx += chunk.replace(b"\n", b"")
        while True:
            end = self._rx.find(CR)
            if end < 0:
                break
            line = bytes(self._rx[:end])
            del self._rx[:end + 1]
            self._command(line)
        if len(self._rx) > _MAX_LINE:  # a client sending without CR must not fill memory
            self._refuse("overlong", bytes(self._rx), f"no CR within {_MAX_LINE} bytes")
            self._rx.clear()

    def _command(self, line: bytes) -> None:
        kind = line[:1]
        if kind in FRAME_COMMANDS:
            if not self.channel_open:
                return self._refuse("frame_while_closed", line)
            try:
                frame = parse_frame(line)
            except FrameValueError as e:
                return self._refuse("bad_frame", line, str(e))
            self._frames.append(frame)
            self._write(b"Z\r" if frame.extended else b"z\r")
            return None
        reply = self._control(line)
        if reply is None:
            return self._refuse("bad_command", line)
        self._write(reply)
        return None

    def _control(self, line: bytes) -> bytes | None:
        """Reply to a non-frame command, or None to refuse it."""
        if line == b"":
            return b""  # an empty command: python-can sends one when no data bitrate is set
        if line in (b"O", b"L"):
            self.channel_open = True
            with self._write_lock:  # the feedback thread may be writing the queue right now
                self._out.clear()  # nothing queued for a previous client leaks to this one
            return CR
        if line == b"C":
            self.channel_open = False
            return CR
        if line in BITRATES or _BIT_TIMING.fullmatch(line):
            if self.channel_open:
                return None
            self.bitrate = BITRATES.get(line)
            return CR
        if line in (b"Z0", b"Z1"):
            self.timestamps = line == b"Z1"
            return CR
        if _ACCEPTED_UNUSED.fullmatch(line):
            return CR
        replies = {b"V": VERSION + CR, b"v": b"vPS01" + CR, b"N": SERIAL + CR, b"F": b"F00" + CR}
        return replies.get(line)

    def _refuse(self, counter: str, line: bytes, detail: str = "") -> None:
        self.counters[counter] += 1
        self._throttle.warning(counter, f"slcan: refused {line[:24]!r}"
                                        + (f" ({detail})" if detail else ""))
        self._write(BEL)
