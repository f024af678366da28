"""Frame indices and capture stamps for blocks delivered by a PortAudio callback.

The sample count is the device clock: without an overflow, consecutive blocks are exactly
``frames / sample_rate`` apart, whatever the scheduling jitter of the callback. Each callback
gives one observation of where that clock stands in system time: the system time now, minus the
device time elapsed since the block's first frame (PortAudio's ``currentTime -
inputBufferAdcTime``). `DeviceClockMapper` keeps the smallest such offset over a sliding
window, which discards late callbacks and follows slow drift of the sound card's crystal.
"""

from __future__ import annotations

from dataclasses import dataclass

from contact_mic.clock import DeviceClockMapper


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

    @property
    def clock_offset_ns(self) -> int:
        return self._clock.offset_ns

    def block(
        self, frames: int, adc_s: float, device_now_s: float, system_now_ns: int, overflow: bool
    ) -> BlockTiming:
        lost = 0
        if overflow and self._expected_adc is not None:
            # PortAudio flags the loss; ADC time says how much was lost.
            lost = max(0, round((adc_s - self._expected_adc) * self._sr))
        first = self._next_frame + lost
        has_times = device_now_s > 0  # PortAudio reports 0 where the host API has no stream time
        if has_times:
            since_first_ns = round((device_now_s - adc_s) * 1e9)
        else:  # a host API without stream times: the block ended about now
            since_first_ns = frames * 10**9 // self._sr
        self._clock.update(first / self._sr, system_now_ns - since_first_ns)
        self._expected_adc = adc_s + frames / self._sr if has_times else None
        self._next_frame = first + frames
        return BlockTiming(first, self._clock.to_system_ns(first / self._sr), lost)
