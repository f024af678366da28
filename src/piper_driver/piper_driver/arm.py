"""The Piper on a python-can bus: receive thread, state assembly, thread-safe send, reconnect.

The receive thread owns the bus: it opens it, reads frames, and on a bus error (bus-off, adapter
unplugged, device gone) closes it and reopens it with exponential back-off. Each successful open
starts a new ``generation`` and forgets the previous feedback, and ``send`` refuses frames
computed for an older generation, so nothing decided before a fault reaches the arm after it.
Bad frames are counted per id and logged (throttled); nothing raises into the loop.
"""
from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import can

from piper_driver.assembly import JointSample
from piper_driver.errors import BusError, MalformedFrameError, UnknownFrameError
from piper_driver.feedback import FeedbackTracker
from piper_driver.protocol import Frame, decode_frame
from piper_driver.realtime import use_realtime_priority
from piper_driver.stats import FrameCounters, ThrottledLog
from piper_driver.teleop import LeaderObserver

log = logging.getLogger(__name__)

CAN_ERR_BUSOFF = 0x40  # error-class bit in the id of a SocketCAN error frame
# Generous: pyserial raises a write timeout whenever a write *took* longer than this, even
# when every byte went out, and a busy machine can stall a thread for tens of ms.
_SEND_TIMEOUT_S = 0.25
_HEALTHY_S = 1.0  # a connection that lasted this long resets the back-off


@dataclass(frozen=True)
class BusConfig:
    """Where the arm is and how hard to try to reach it again."""

    interface: str = "socketcan"
    channel: str = "can0"
    bitrate: int = 1_000_000
    receive_timeout_s: float = 0.05
    reconnect_min_s: float = 0.1
    reconnect_max_s: float = 2.0
    slcan_open_delay_s: float = 0.0  # python-can waits 2 s after opening a serial port by default
    teleop_timeout_s: float = 0.5
    realtime_priority: int = 0  # SCHED_FIFO priority of the receive thread (0: normal)

    def __post_init__(self) -> None:
        if self.interface not in can.VALID_INTERFACES:
            raise ValueError(f"interface {self.interface!r} is not a python-can interface; "
                             f"use one of {sorted(can.VALID_INTERFACES)}")
        if not self.channel:
            raise ValueError("channel must not be empty")
        if self.bitrate <= 0:
            raise ValueError(f"bitrate must be > 0, got {self.bitrate}")
        if not 0 < self.reconnect_min_s <= self.reconnect_max_s:
            raise ValueError(f"need 0 < reconnect_min_s <= reconnect_max_s, got "
                             f"{self.reconnect_min_s} and {self.reconnect_max_s}")
        if self.receive_timeout_s <= 0 or self.teleop_timeout_s <= 0:
            raise ValueError("receive_timeout_s and teleop_timeout_s must be > 0")
        if self.slcan_open_delay_s < 0:
            raise ValueError(f"slcan_open_delay_s must be >= 0, got {self.slcan_open_delay_s}")


def open_bus(config: BusConfig) -> can.BusABC:
    """Open the configured bus or raise BusError naming interface and channel."""
    kwargs: dict[str, object] = {"interface": config.interface, "channel": config.channel,
                                 "bitrate": config.bitrate}
    if config.interface == "slcan":
        kwargs["sleep_after_open"] = config.slcan_open_delay_s
    try:
        return can.Bus(**kwargs)
    except (can.CanError, OSError, ValueError) as e:
        raise BusError(f"cannot open {config.interface} bus on {config.channel!r}: {e}") from e


def _describe(error: BaseException) -> str:
    """python-can often replaces the cause's text with a generic one: keep both."""
    cause = error.__cause__
    if cause is None or str(cause) in str(error):
        return str(error)
    return f"{error} ({cause})"


def to_message(frame: Frame) -> can.Message:
    return can.Message(arbitration_id=frame.can_id, data=frame.encode(), is_extended_id=False)


StateCallback = Callable[[JointSample], None]


class PiperArm:
    """One arm on one bus; ``start()`` launches the receive thread, ``close()`` stops it."""

    def __init__(self, config: BusConfig, *, on_state: StateCallback | None = None,
                 on_leader: StateCallback | None = None) -> None:
        self.config = config
        self.counters = FrameCounters()
        self.feedback = FeedbackTracker()
        self.leader = LeaderObserver(config.teleop_timeout_s)
        self._on_state = on_state
        self._on_leader = on_leader
        self._bus: can.BusABC | None = None
        self._tx_lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._fault: str | None = None
        self._throttle = ThrottledLog(log)
        self.latest: JointSample | None = None
        self.generation = 0
        self.last_error = ""
        self.faults = 0
        self.error_frames = 0
        self.link_errors = 0
        self.callback_errors = 0
        self.tx_frames = 0
        self.tx_refused = 0

    # --- lifecycle -------------------------------------------------------------------------------

    def start(self) -> None:
        if self._thread is not None:
            return
        self._thread = threading.Thread(target=self._run, name="piper-rx", daemon=True)
        self._thread.start()

    def close(self) -> None:
        """Stop the receive thread and shut the bus; safe to call twice."""
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=2.0)
        self._close_bus()

    def __enter__(self) -> PiperArm:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def thread_id(self) -> int | None:
        """Native id of the receive thread (for per-thread CPU accounting)."""
        return self._thread.native_id if self._thread is not None else None

    @property
    def connected(self) -> bool:
        return self._bus is not None and self._fault is None

    def teleop_active(self, now: float | None = None) -> bool:
        return self.leader.active(time.monotonic() if now is None else now)

    # --- sending ---------------------------------------------------------------------------------

    def send(self, frames: Sequence[Frame], generation: int | None = None) -> bool:
        """Send frames in order; False (and counted) when down or ``generation`` is out of date."""
        messages = [to_message(f) for f in frames]
        with self._tx_lock:
            bus = self._bus
            if bus is None or self._fault is not None or (
                    generation is not None and generation != self.generation):
                self.tx_refused += len(messages)
                return False
            try:
                for message in messages:
                    bus.send(message, timeout=_SEND_TIMEOUT_S)
            except (can.CanError, OSError) as e:
                self._report_fault(f"send failed: {_describe(e)}")
                return False
        self.tx_frames += len(messages)
        return True

    # --- receive thread --------------------------------------------------------------------------

    def _run(self) -> None:
        use_realtime_priority(self.config.realtime_priority, "CAN receive")
        delay = self.config.reconnect_min_s
        opened = 0.0
        while not self._stop.is_set():
            if self._bus is None:
                if self._open():
                    opened = time.monotonic()
                else:
                    self._stop.wait(delay)
                    delay = min(2 * delay, self.config.reconnect_max_s)
                continue
            if self._fault is not None:
                self._close_bus()
                if time.monotonic() - opened > _HEALTHY_S:  # not a flapping bus: retry soon
                    delay = self.config.reconnect_min_s
                self._stop.wait(delay)
                delay = min(2 * delay, self.config.reconnect_max_s)
                continue
            self._receive_one()

    def _receive_one(self) -> None:
        bus = self._bus
        if bus is None:
            return
        try:
            msg = bus.recv(self.config.receive_timeout_s)
        except (can.CanError, OSError) as e:
            self._report_fault(f"receive failed: {_describe(e)}")
            return
        except (ValueError, IndexError) as e:  # a garbled line from a serial adapter
            self.link_errors += 1
            self._throttle.warning("link", f"undecodable data from {self.config.channel}: {e}")
            return
        if msg is not None:
            self._handle(msg)

    def _handle(self, msg: can.Message) -> None:
        can_id = msg.arbitration_id
        if msg.is_error_frame:
            self.error_frames += 1
            if can_id & CAN_ERR_BUSOFF:
                self._report_fault("bus-off reported by the CAN controller")
            return
        counters = self.counters
        try:
            if msg.is_extended_id or msg.is_remote_frame:
                raise UnknownFrameError(can_id)
            frame = decode_frame(can_id, msg.data)
        except UnknownFrameError as e:
            counters.unknown[can_id] += 1
            self._throttle.warning(("unknown", can_id), f"ignored {e}")
            return
        except MalformedFrameError as e:
            counters.malformed[can_id] += 1
            counters.last_error[can_id] = e.reason
            self._throttle.warning(("malformed", can_id), f"ignored {e}")
            return
        counters.received[can_id] += 1
        now = time.monotonic()
        stamp = msg.timestamp or time.time()
        sample = self.feedback.add(frame, stamp, now)
        if sample is not None:
            self.latest = sample
            self._deliver(self._on_state, sample)
            return
        leader = self.leader.add(frame, stamp, now)
        if leader is not None:
            self._deliver(self._on_leader, leader)

    def _deliver(self, callback: StateCallback | None, sample: JointSample) -> None:
        if callback is None:
            return
        try:
            callback(sample)
        except Exception as e:  # a subscriber's bug must not stop the bus
            self.callback_errors += 1
            self._throttle.warning(("callback", type(e).__name__), f"state callback failed: {e!r}")

    # --- connection ------------------------------------------------------------------------------

    def _open(self) -> bool:
        try:
            bus = open_bus(self.config)
        except BusError as e:
            self._throttle.warning("open", f"{e}; retrying")
            self.last_error = str(e)
            return False
        with self._tx_lock:
            self._bus = bus
            self._fault = None
            self.latest = None
            self.generation += 1
            self.feedback = FeedbackTracker(self.generation)
        log.info("%s bus on %s open (connection %d)", self.config.interface, self.config.channel,
                 self.generation)
        return True

    def _report_fault(self, reason: str) -> None:
        if self._fault is None:
            self.faults += 1
            log.error("CAN bus %s: %s; reopening with back-off", self.config.channel, reason)
        self._fault = reason
        self.last_error = reason

    def _close_bus(self) -> None:
        with self._tx_lock:
            bus, self._bus = self._bus, None
            self.latest = None
        if bus is None:
            return
        try:
            bus.shutdown()
        except Exception as e:  # the device may already be gone; closing must still finish
            log.debug("closing %s: %r", self.config.channel, e)
