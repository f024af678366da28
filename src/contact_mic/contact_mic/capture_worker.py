"""Capture worker: the one process that talks to PortAudio, streaming blocks to the node.

PortAudio calls can block forever once a device or the JACK server vanishes (closing the stream
or terminating PortAudio waits on the dead server), so the node runs capture here and replaces
the whole process to reopen a device. Records on stdout are ``type (1 byte) | length (u32 LE) |
payload``: ``R`` ready (device name), ``E`` error (class name, newline, message; then exit),
``B`` block
(``<QqIII`` first_frame, stamp_ns, lost_frames, overflow, frames; then float32 frames x channels).
"""

from __future__ import annotations

import argparse
import queue
import struct
import sys
import time
from typing import BinaryIO

from contact_mic.blocks import BlockStamper
from contact_mic.devices import check_settings, resolve_device
from contact_mic.errors import ContactMicError

RECORD = struct.Struct("<cI")
BLOCK = struct.Struct("<QqIII")
READY, ERROR, DATA = b"R", b"E", b"B"
EXIT_STOPPED = 3


def write_record(out: BinaryIO, kind: bytes, payload: bytes) -> None:
    out.write(RECORD.pack(kind, len(payload)) + payload)
    out.flush()


def run(device: str, sample_rate: int, channels: int, block_frames: int, out: BinaryIO) -> int:
    import sounddevice as sd

    try:
        index = resolve_device(sd, device)
        check_settings(sd, index, sample_rate, channels)
    except ContactMicError as e:
        write_record(out, ERROR, f"{type(e).__name__}\n{e}".encode())
        return 2
    stamper = BlockStamper(sample_rate)
    blocks: queue.SimpleQueue[bytes] = queue.SimpleQueue()

    def on_block(indata, frames, time_info, status) -> None:  # PortAudio's thread: no I/O here
        timing = stamper.block(
            frames,
            time_info.inputBufferAdcTime,
            time_info.currentTime,
            time.time_ns(),
            bool(status.input_overflow),
        )
        header = BLOCK.pack(
            timing.first_frame,
            timing.stamp_ns,
            timing.lost_frames,
            int(bool(status.input_overflow)),
            frames,
        )
        blocks.put(header + indata.tobytes())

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
    while True:
        try:
            write_record(out, DATA, blocks.get(timeout=0.2))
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
    a = p.parse_args(argv)
    return run(a.device, a.sample_rate, a.channels, a.block_frames, sys.stdout.buffer)


if __name__ == "__main__":
    sys.exit(main())
