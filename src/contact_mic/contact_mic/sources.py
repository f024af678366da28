"""Where audio blocks come from: a PortAudio input device, or a WAV/FLAC file.

A source hands out `CapturedBlock`s from its own thread of delivery (the PortAudio callback, or
the caller's thread for files); `read()` never blocks longer than its timeout, so the node can
notice a stalled device. A block of a file that does not decode, or holds samples that are not
finite numbers, is skipped like a lost block: counted, logged, and announced by the next block's
``lost_frames``.
"""

from __future__ import annotations

import abc
import logging
import queue
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from audio_vla_core.resource import Resource
from contact_mic.capture_worker import BLOCK, DATA, READY, RECORD, SCHEDULING
from contact_mic.config import ContactMicConfig
from contact_mic.errors import (
    AudioFileError,
    ContactMicError,
    DeviceNotFoundError,
    DeviceUnavailableError,
    UnsupportedSettingsError,
)

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class CapturedBlock:
    first_frame: int  # index since capture start; jumps over lost frames
    data: np.ndarray  # frames x channels float32
    stamp_ns: int  # capture time of the first frame (system clock)
    lost_frames: int = 0  # frames lost just before this block (overflow or reopen)


class AudioSource(Resource):
    @abc.abstractmethod
    def read(self, timeout: float) -> CapturedBlock | None:
        """The next block, or None if none arrived within ``timeout`` seconds."""

    @property
    @abc.abstractmethod
    def description(self) -> str: ...


class DeviceSource(AudioSource):
    """Blocks from a PortAudio input device, captured by a `capture_worker` child process.

    Reopening replaces the worker (PortAudio cannot be trusted to close a vanished device), and
    the frames an outage cost are added to ``first_frame`` from the gap between the stamps, so
    the stream stays indexed by capture time across reopens.
    """

    OPEN_TIMEOUT_S = 10.0

    def __init__(self, config: ContactMicConfig) -> None:
        self._config = config
        self._queue: queue.SimpleQueue[CapturedBlock | str] = queue.SimpleQueue()
        self._worker: subprocess.Popen | None = None
        self._reader: threading.Thread | None = None
        self._base_frame = 0  # first_frame of the current worker's frame 0
        self._end_frame = 0  # one past the last frame delivered
        self._end_stamp_ns: int | None = None  # capture time just past the last frame
        self._pending_lost = 0
        self.overflows = 0  # blocks PortAudio flagged as input overflow
        self.unflagged_gaps = 0  # losses found by the device clock that PortAudio did not flag
        self.capture_thread = ""  # scheduling of the thread PortAudio calls, e.g. "SCHED_FIFO 60"
        self.device_name = config.device or "default input"

    @property
    def description(self) -> str:
        return f"device '{self.device_name}'"

    def open(self) -> None:
        c = self._config
        self._queue = queue.SimpleQueue()
        self._worker = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "contact_mic.capture_worker",
                "--device",
                c.device,
                "--sample-rate",
                str(c.sample_rate),
                "--channels",
                str(c.channels),
                "--block-frames",
                str(c.block_frames),
                "--realtime-priority",
                str(c.realtime_priority),
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        first = self._start_reader(self._worker)
        if isinstance(first, str):
            self.close()
            kind, _, message = first.partition("\n")
            raise _WORKER_ERRORS.get(kind, DeviceUnavailableError)(message or kind)
        self.device_name = first.name
        self._base_frame = self._end_frame
        self._pending_lost = -1 if self._end_stamp_ns is not None else 0

    def _start_reader(self, worker: subprocess.Popen) -> _Ready | str:
        ready: queue.SimpleQueue[_Ready | str] = queue.SimpleQueue()
        self._reader = threading.Thread(
            target=self._read_records, args=(worker, ready), name="capture-reader", daemon=True
        )
        self._reader.start()
        try:
            return ready.get(timeout=self.OPEN_TIMEOUT_S)
        except queue.Empty:
            return f"the capture worker did not start within {self.OPEN_TIMEOUT_S:g} s"

    def _read_records(self, worker: subprocess.Popen, ready: queue.SimpleQueue) -> None:
        stream = worker.stdout
        channels = self._config.channels
        announced = False
        while True:
            head = stream.read(RECORD.size)
            if len(head) < RECORD.size:
                message = "DeviceUnavailableError\nthe capture worker exited"
                break
            kind, length = RECORD.unpack(head)
            payload = stream.read(length)
            if len(payload) < length or (kind == DATA and not _whole_block(payload, channels)):
                message = "DeviceUnavailableError\nthe capture worker sent a broken record"
                break
            if kind == DATA:
                first, stamp, lost, overflow, frames = BLOCK.unpack_from(payload)
                data = np.frombuffer(payload, np.float32, offset=BLOCK.size).reshape(
                    frames, channels
                )
                self.overflows += overflow
                self.unflagged_gaps += bool(lost and not overflow)
                self._queue.put(CapturedBlock(first, data, stamp, lost))
            elif kind == SCHEDULING:
                self.capture_thread = payload.decode(errors="replace")
            elif kind == READY:
                announced = True
                ready.put(_Ready(payload.decode(errors="replace")))
            else:
                message = payload.decode(errors="replace")
                break
        (self._queue if announced else ready).put(message)

    def read(self, timeout: float) -> CapturedBlock | None:
        try:
            item = self._queue.get(timeout=timeout)
        except queue.Empty:
            return None
        if isinstance(item, str):  # the worker ended; the node sees a stall and reopens
            return None
        sr = self._config.sample_rate
        lost = item.lost_frames
        if self._pending_lost < 0 and self._end_stamp_ns is not None:
            # First block after a reopen: what the outage cost, by the system clock.
            lost += max(0, round((item.stamp_ns - self._end_stamp_ns) * sr / 1e9))
            self._base_frame += lost
        self._pending_lost = 0
        block = CapturedBlock(self._base_frame + item.first_frame, item.data, item.stamp_ns, lost)
        self._end_frame = block.first_frame + len(block.data)
        self._end_stamp_ns = block.stamp_ns + len(block.data) * 10**9 // sr
        return block

    def reopen(self) -> None:
        self.close()
        self.open()

    def close(self) -> None:
        worker, self._worker = self._worker, None
        if worker is not None and worker.poll() is None:
            worker.terminate()
            try:
                worker.wait(timeout=1.0)
            except subprocess.TimeoutExpired:
                worker.kill()  # stuck inside PortAudio
                worker.wait(timeout=1.0)
        if self._reader is not None:
            self._reader.join(timeout=1.0)
            self._reader = None


def _whole_block(payload: bytes, channels: int) -> bool:
    """A block record holds its header and exactly the frames it announces."""
    if len(payload) < BLOCK.size:
        return False
    frames = BLOCK.unpack_from(payload)[-1]
    return len(payload) == BLOCK.size + frames * channels * 4


@dataclass(frozen=True)
class _Ready:
    name: str


_WORKER_ERRORS: dict[str, type[ContactMicError]] = {
    cls.__name__: cls
    for cls in (DeviceNotFoundError, UnsupportedSettingsError, DeviceUnavailableError)
}


class FileSource(AudioSource):
    """A WAV/FLAC file cut into step-sized blocks, paced in real time or as fast as read.

    libsndfile's decoders stop for good at damage (a FLAC frame that lost sync), so a block that
    does not decode is skipped by reopening the file just past it.
    """

    def __init__(self, config: ContactMicConfig) -> None:
        self._config = config
        self._path = Path(config.file)
        self._file: Any = None
        self._next_frame = 0
        self._start_ns = 0
        self._pos = 0  # where the next block starts in the file (differs when looping)
        self._length = 0  # frames in the file, as its header says
        self._lost = 0  # frames skipped since the last block delivered
        self._reopen = False
        self.finished = False
        self.damaged_blocks = 0

    @property
    def description(self) -> str:
        return f"file '{self._path}'"

    def open(self) -> None:
        c = self._config
        self._file = self._open_file()
        if self._file.samplerate != c.sample_rate or self._file.channels != c.channels:
            found = f"{self._file.channels} ch at {self._file.samplerate} Hz"
            self._file.close()
            raise AudioFileError(
                f"{self._path} is {found}; the node is set to {c.channels} ch at "
                f"{c.sample_rate} Hz (set sample_rate/channels to match the file)"
            )
        self._length = self._file.frames
        self._start_ns = time.time_ns()

    def _open_file(self) -> Any:
        import soundfile as sf

        try:
            return sf.SoundFile(str(self._path))
        except TypeError as e:  # soundfile's answer to a .raw name: headerless audio
            raise AudioFileError(
                f"cannot read audio file {self._path}: headerless (RAW) audio is not supported; "
                "use a WAV or FLAC file"
            ) from e
        except (OSError, RuntimeError) as e:  # soundfile raises LibsndfileError(RuntimeError)
            raise AudioFileError(f"cannot read audio file {self._path}: {e}") from e

    def read(self, timeout: float) -> CapturedBlock | None:
        c = self._config
        if self.finished:
            time.sleep(timeout)
            return None
        stamp = self._start_ns + self._next_frame * 10**9 // c.sample_rate
        if c.realtime:
            # A block is delivered when its last frame would have been captured.
            wait = (stamp + c.block_frames * 10**9 // c.sample_rate - time.time_ns()) / 1e9
            if wait > timeout:
                time.sleep(timeout)
                return None
            if wait > 0:
                time.sleep(wait)
        try:
            data = self._read_block()
        except (AudioFileError, RuntimeError) as e:
            self._skip_damaged(str(e))
            return None
        if not len(data):
            self.finished = True
            return None
        if not np.isfinite(data).all():
            self._drop(len(data), "samples that are not finite numbers")
            return None
        block = CapturedBlock(self._next_frame, data, stamp, self._lost)
        self._next_frame += len(data)
        self._lost = 0
        return block

    def _read_block(self) -> np.ndarray:
        if self._reopen:
            self._file = self._open_file()
            self._file.seek(self._pos)
            self._reopen = False
        frames = self._config.block_frames
        data = self._file.read(frames, dtype="float32", always_2d=True)
        if len(data) < frames and self._config.loop:
            self._file.seek(0)
            rest = self._file.read(frames - len(data), dtype="float32", always_2d=True)
            data = np.concatenate([data, rest])
        self._pos = self._file.tell()
        return data

    def _skip_damaged(self, reason: str) -> None:
        """Give up the block at ``_pos``; the next read reopens the file after it."""
        frames = self._config.block_frames
        self._file.close()
        self._reopen = True
        self._pos += frames
        if self._pos >= self._length:
            if self._config.loop and self._length:
                self._pos %= self._length
            else:
                self.finished = True
        self._drop(frames, f"does not decode: {reason}")

    def _drop(self, frames: int, reason: str) -> None:
        self.damaged_blocks += 1
        if not self._lost:  # once per damaged stretch; the node reports the frames it lost
            log.warning("%s: skipping frames from %d on: %s", self.description,
                        self._next_frame, reason)
        self._lost += frames
        self._next_frame += frames

    def close(self) -> None:
        file, self._file = self._file, None
        self._reopen = False
        if file is not None:
            file.close()
