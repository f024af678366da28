"""Capture worker: the one process that talks to PortAudio, streaming blocks to the node.

PortAudio calls can block forever once a device or the JACK server vanishes (closing the stream
or terminating PortAudio waits on the dead server), so the node runs capture here and replaces
the whole process to reopen a device. Records on stdout are ``type (1 byte) | length (u32 LE) |
payload``: ``R`` ready (device name), ``E`` error (class name, newline, message; then exit),
``S`` scheduling of the capture thread (e.g. ``SCHED_FIFO 60``, sent with the first block),
``B`` block
(``<QqIII`` first_frame, stamp_ns, lost_frames, overflow, frames; then float32 frames x channels).

Real-time priority: the callback runs on the host API's thread (JACK's process thread, or
PortAudio's ALSA thread), which must copy each period before the device or server overwrites
it: a JACK client that misses one cycle loses that cycle. Other SCHED_FIFO threads on the PC
(the Piper driver's control and receive threads run at 50 and 49) preempt it whenever they are
runnable, so with ``--realtime-priority N`` the callback thread is raised to SCHED_FIFO N on its
first call (never lowered, if the host API already gave it more) and the thread that forwards
blocks, which takes the same GIL, to N - 1.
"""

from __future__ import annotations

import argparse
import os
import queue
import struct
import sys
import time
from typing import BinaryIO

from contact_mic.blocks import BlockStamper
from contact_mic.devices import check_settings, resolve_device
from contact_mic.errors import ContactMicError
from piper_driver.realtime import use_realtime_priority

RECORD = struct.Struct("<cI")
BLOCK = struct.Struct("<QqIII")
READY, ERROR, DATA, SCHEDULING = b"R", b"E", b"B", b"S"
EXIT_STOPPED = 3
_POLICIES = {os.SCHED_OTHER: "SCHED_OTHER", os.SCHED_FIFO: "SCHED_FIFO", os.SCHED_RR: "SCHED_RR"}


def write_record(out: BinaryIO, kind: bytes, payload: bytes) -> None:
    out.write(RECORD.pack(kind, len(payload)) + payload)
    out.flush()


def thread_scheduling() -> str:
    """The calling thread's policy and real-time priority, e.g. ``SCHED_FIFO 60``."""
    policy = os.sched_getscheduler(0)
    name = _POLICIES.get(policy, f"policy {policy}")
    return f"{name} {os.sched_getparam(0).sched_priority}" if policy != os.SCHED_OTHER else name


def raise_priority(priority: int, thread: str) -> None:
    """SCHED_FIFO ``priority`` for the calling thread, unless it already has at least that."""
    current = os.sched_getparam(0).sched_priority
    if os.sched_getscheduler(0) in (os.SCHED_FIFO, os.SCHED_RR) and current >= priority:
        return
    use_realtime_priority(priority, thread)


def run(
    device: str,
    sample_rate: int,
    channels: int,
    block_frames: int,
    out: BinaryIO,
    realtime_priority: int = 0,
) -> int:
    import sounddevice as sd

    try:
        index = resolve_device(sd, device)
        check_settings(sd, index, sample_rate, channels)
    except ContactMicError as e:
        write_record(out, ERROR, f"{type(e).__name__}\n{e}".encode())
        return 2
    stamper = BlockStamper(sample_rate)
    records: queue.SimpleQueue[tuple[bytes, bytes]] = queue.SimpleQueue()
    first_call = [True]

    def on_block(indata, frames, time_info, status) -> None:  # PortAudio's thread: no I/O here
        now_ns, steady_ns = time.time_ns(), time.monotonic_ns()
        if first_call[0]:
            first_call[0] = False
            if realtime_priority > 0:
                raise_priority(realtime_priority, "audio capture")
            records.put((SCHEDULING, thread_scheduling().encode()))
        timing = stamper.block(
            frames,
            time_info.inputBufferAdcTime,
            time_info.currentTime,
            now_ns,
            bool(status.input_overflow),
            monotonic_ns=steady_ns,
        )
        header = BLOCK.pack(
            timing.first_frame,
            timing.stamp_ns,
            timing.lost_frames,
            int(bool(status.input_overflow)),
            frames,
        )
        records.put((DATA, header + indata.tobytes()))

    try:
        stream = sd.InputStream(
            device=index,
            samplerate=sample_rate,
            channels=channels,
            dtype="float32",
            blocksize=block_frames,
            latency="low",
            callback=on_block,
        )
        stream.start()
    except sd.PortAudioError as e:
        write_record(out, ERROR, f"DeviceUnavailableError\ncannot start capture: {e}".encode())
        return 2
    write_record(out, READY, sd.query_devices(index)["name"].encode())
    if realtime_priority > 1:
        raise_priority(realtime_priority - 1, "capture forwarding")
    while True:
        try:
            write_record(out, *records.get(timeout=0.2))
        except queue.Empty:
            if not stream.active:
                write_record(out, ERROR, b"DeviceUnavailableError\nthe device stopped delivering")
                return EXIT_STOPPED
        except BrokenPipeError:
            return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--device", default="")
    p.add_argument("--sample-rate", type=int, required=True)
    p.add_argument("--channels", type=int, required=True)
    p.add_argument("--block-frames", type=int, required=True)
    p.add_argument("--realtime-priority", type=int, default=0)
    a = p.parse_args(argv)
    return run(
        a.device,
        a.sample_rate,
        a.channels,
        a.block_frames,
        sys.stdout.buffer,
        a.realtime_priority,
    )


if __name__ == "__main__":
    sys.exit(main())
