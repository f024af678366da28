"""Mapping a device clock (PortAudio's stream time, in which ADC times are given) to ROS time.

Each callback gives a pair (device "now", system now). Their difference is the clock offset
plus the callback's scheduling delay, which is never negative; the smallest difference over a
sliding window is therefore the best offset estimate, and the window lets it follow slow drift
between the sound card's crystal and the system clock.
"""

from __future__ import annotations

from collections import deque


class DeviceClockMapper:
    def __init__(self, window: int = 250) -> None:
        self._window = window
        self._count = 0
        self._candidates: deque[tuple[int, int]] = deque()  # (index, offset_ns), offsets rising

    def update(self, device_now_s: float, system_now_ns: int) -> None:
        offset = system_now_ns - round(device_now_s * 1e9)
        while self._candidates and self._candidates[-1][1] >= offset:
            self._candidates.pop()
        self._candidates.append((self._count, offset))
        while self._candidates[0][0] <= self._count - self._window:
            self._candidates.popleft()
        self._count += 1

    @property
    def ready(self) -> bool:
        return bool(self._candidates)

    @property
    def offset_ns(self) -> int:
        if not self._candidates:
            raise RuntimeError("no clock sample yet")
        return self._candidates[0][1]

    def to_system_ns(self, device_time_s: float) -> int:
        return round(device_time_s * 1e9) + self.offset_ns
