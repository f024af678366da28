"""How the simulator reaches its bus: a small link protocol and the python-can implementation."""
from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Protocol

import can

log = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class RawFrame:
    """A CAN 2.0 frame as it travels, before any Piper decoding."""

    can_id: int
    data: bytes
    extended: bool = False
    remote: bool = False


# Frames any receiver must refuse: an id the protocol lacks, a short joint frame, an extended id.
GARBAGE: tuple[RawFrame, ...] = (
    RawFrame(0x7F0, bytes(8)),
    RawFrame(0x2A5, b"\x00\x01\x02"),
    RawFrame(0x2A5, bytes(8), extended=True),
)


class FrameLink(Protocol):
    def send(self, frame: RawFrame) -> None: ...

    def recv(self, timeout: float) -> RawFrame | None: ...

    def send_garbage(self) -> None:
        """Put frames on the link that a correct receiver must reject (fault injection)."""

    def close(self) -> None: ...


class CanBusLink:
    """A python-can bus (e.g. ``virtual`` in-process, or a real interface) as a link."""

    def __init__(self, bus: can.BusABC) -> None:
        self.bus = bus
        self.send_errors = 0

    def send(self, frame: RawFrame) -> None:
        try:
            self.bus.send(can.Message(arbitration_id=frame.can_id, data=frame.data,
                                      is_extended_id=frame.extended, is_remote_frame=frame.remote))
        except can.CanError as e:  # the simulated arm keeps running whatever the bus does
            self.send_errors += 1
            log.debug("sim send failed: %s", e)

    def recv(self, timeout: float) -> RawFrame | None:
        msg = self.bus.recv(timeout)
        if msg is None or msg.is_error_frame:
            return None
        return RawFrame(msg.arbitration_id, bytes(msg.data), msg.is_extended_id,
                        msg.is_remote_frame)

    def send_garbage(self) -> None:
        for frame in GARBAGE:
            self.send(frame)

    def close(self) -> None:
        self.bus.shutdown()
