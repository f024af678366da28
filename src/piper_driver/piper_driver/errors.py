"""Errors of piper_driver; each one is a single readable line for the operator."""
from __future__ import annotations

from audio_vla_core.errors import AudioVlaError


class PiperError(AudioVlaError):
    """Root of the driver's errors."""


class ProtocolError(PiperError):
    """A CAN frame could not be turned into a typed frame (or back)."""


class FrameValueError(ProtocolError, ValueError):
    """A frame field, or an SLCAN line, is outside what the wire format or the protocol allows."""


class UnknownFrameError(ProtocolError):
    """A frame id the Piper protocol does not define (counted per id by the receiver)."""

    def __init__(self, can_id: int) -> None:
        super().__init__(f"unknown CAN id 0x{can_id:03X}")
        self.can_id = can_id


class MalformedFrameError(ProtocolError):
    """A known frame id with a wrong length or an out-of-domain field (counted per id)."""

    def __init__(self, can_id: int, reason: str) -> None:
        super().__init__(f"malformed frame 0x{can_id:03X}: {reason}")
        self.can_id = can_id
        self.reason = reason


class BusError(PiperError):
    """The CAN bus could not be opened or used; the message names interface and channel."""


class CommandRejected(PiperError, ValueError):
    """A joint command or action chunk was refused; ``reason`` is the counter it is filed under."""

    def __init__(self, reason: str, detail: str) -> None:
        super().__init__(f"{reason}: {detail}")
        self.reason = reason
