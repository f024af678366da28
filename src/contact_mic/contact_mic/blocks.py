"""Frame indices and capture stamps for blocks delivered by a PortAudio callback.

The sample count is the device clock: without a loss, consecutive blocks are exactly
``frames / sample_rate`` apart, whatever the scheduling jitter of the callback. Each callback
gives one observation of where that clock stands in system time: the system time now, minus the
device time elapsed since the block's first frame (PortAudio's ``currentTime -
inputBufferAdcTime``). `DeviceClockMapper` keeps the smallest such offset over a sliding
window, which discards late callbacks and follows slow drift of the sound card's crystal.

Lost frames are sized against the device clock too, in monotonic time (a stepped system
clock must not look like a loss). A loss of L frames moves every later observation
L / sample_rate later, where a late callback moves only its own; the reference is the earliest
observation of the last ~1 s (from 2 s after the start on), so drift stays far below the
tolerance. So:

- a block PortAudio flags as an input overflow is charged the ADC-time gap when the clock
  confirms it, and the clock's own gap when the ADC times claim more than the clock shows
  (JACK's ADC times come from its time estimate, which jumps when the server itself runs late
  and loses nothing);
- a loss PortAudio does not flag (JACK reports only some of the cycles a client misses) shows as
  every observation staying late: once ``CONFIRM_BLOCKS`` blocks in a row are all later than
  ``TOLERANCE_S``, the least late of them is charged as lost just before the latest block. Such
  a gap is placed that many blocks late (the blocks in between are stamped early by the lost
  time); counting it keeps first_frame on the device clock from there on.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from contact_mic.clock import DeviceClockMapper

# Lateness a loss must exceed: a capture thread above the other real-time work is late by
# 0.08 ms at p99.9 (JACK, measured); smaller unflagged losses are not seen.
TOLERANCE_S = 0.002
# Blocks in a row that must all be late before an unflagged loss is charged: with the capture
# thread below busy SCHED_FIFO threads, 3 in a row were sometimes late by >2 ms and 5 never were
# (60 s runs); 8 keeps a margin and places the gap 0.3 s late.
CONFIRM_BLOCKS = 8
# Observations that give the reference offset for sizing a loss: the last ~1 s, short enough
# that crystal drift or system-clock slewing (even 500 ppm) stays well under TOLERANCE_S.
REFERENCE_BLOCKS = 25
# Blocks after the stream starts that are not used as the reference: a JACK graph settles when a
# client joins (the new client misses cycles, the dummy driver restarts its clock), so the first
# observations can be off by tens of ms. Unflagged losses are found from the next second on.
WARMUP_BLOCKS = 50


@dataclass(frozen=True)
class BlockTiming:
    first_frame: int  # index since capture start; jumps over lost frames
    stamp_ns: int  # capture time of the first frame (system clock)
    lost_frames: int  # frames lost just before this block


class BlockStamper:
    def __init__(self, sample_rate: int) -> None:
        self._sr = sample_rate
        self._clock = DeviceClockMapper()
        self._next_frame = 0
        self._expected_adc: float | None = None
        self._reference: deque[int] = deque(maxlen=REFERENCE_BLOCKS)  # offsets, ns
        self._late: deque[int] = deque(maxlen=CONFIRM_BLOCKS)  # ns behind the reference
        self._blocks = 0

    @property
    def clock_offset_ns(self) -> int:
        return self._clock.offset_ns

    def block(
        self,
        frames: int,
        adc_s: float,
        device_now_s: float,
        system_now_ns: int,
        overflow: bool,
        *,
        monotonic_ns: int | None = None,
    ) -> BlockTiming:
        """Index and stamp the block delivered now (``system_now_ns``: the system clock that stamps
        are in; ``monotonic_ns``: a clock that never steps, for sizing losses)."""
        has_times = device_now_s > 0  # PortAudio reports 0 where the host API has no stream time
        if has_times:
            since_first_ns = round((device_now_s - adc_s) * 1e9)
        else:  # a host API without stream times: the block ended about now
            since_first_ns = frames * 10**9 // self._sr
        observed_ns = system_now_ns - since_first_ns  # this block's first frame, if none lost
        steady_ns = (system_now_ns if monotonic_ns is None else monotonic_ns) - since_first_ns
        # How much later than the recent device clock: lost frames plus this callback's delay.
        behind_ns = 0
        if self._reference:
            behind_ns = steady_ns - round(self._next_frame * 1e9 / self._sr) - min(self._reference)
        if overflow:
            lost = self._flagged_loss(adc_s if has_times else None, behind_ns)
            self._late.clear()
        else:
            lost = self._unflagged_loss(behind_ns)
        first = self._next_frame + lost
        self._clock.update(first / self._sr, observed_ns)
        self._blocks += 1
        if self._blocks > WARMUP_BLOCKS:
            self._reference.append(steady_ns - round(first * 1e9 / self._sr))
        self._expected_adc = adc_s + frames / self._sr if has_times else None
        self._next_frame = first + frames
        return BlockTiming(first, self._clock.to_system_ns(first / self._sr), lost)

    def _frames(self, ns: int) -> int:
        return max(0, round(ns * self._sr / 1e9))

    def _flagged_loss(self, adc_s: float | None, behind_ns: int) -> int:
        by_clock = self._frames(behind_ns) if behind_ns > TOLERANCE_S * 1e9 else 0
        if adc_s is None or self._expected_adc is None:
            return by_clock
        by_adc = self._frames(round((adc_s - self._expected_adc) * 1e9))
        if not self._reference or by_adc <= self._frames(behind_ns) + TOLERANCE_S * self._sr:
            return by_adc  # the clock confirms PortAudio's ADC times (or cannot tell yet)
        return by_clock

    def _unflagged_loss(self, behind_ns: int) -> int:
        self._late.append(behind_ns)
        if (
            len(self._reference) < REFERENCE_BLOCKS  # not in the first 3 s
            or len(self._late) < CONFIRM_BLOCKS
            or min(self._late) <= TOLERANCE_S * 1e9
        ):
            return 0
        # The reference's offsets from before the loss stay right once the loss is counted.
        lost = self._frames(min(self._late))
        self._late.clear()
        return lost
