"""Counters and rates for diagnostics, and logging that cannot flood at bus rates."""
from __future__ import annotations

import logging
import time
from collections import Counter
from collections.abc import Callable, Hashable


class FrameCounters:
    """Per-id counts of received, unknown and malformed frames.

    Written by the receive thread only; readers take copies (dict copies are atomic under the
    GIL), so no lock sits on the per-frame path.
    """

    def __init__(self, clock: Callable[[], float] = time.monotonic) -> None:
        self.received: Counter[int] = Counter()
        self.unknown: Counter[int] = Counter()
        self.malformed: Counter[int] = Counter()
        self.last_error: dict[int, str] = {}
        self._clock = clock
        self._last_counts: dict[int, int] = {}
        self._last_time = clock()

    def rates(self) -> dict[int, float]:
        """Frames/s per id since the previous call (one consumer: the diagnostics)."""
        now = self._clock()
        counts = dict(self.received)
        span = max(now - self._last_time, 1e-9)
        rates = {i: (n - self._last_counts.get(i, 0)) / span for i, n in counts.items()}
        self._last_counts, self._last_time = counts, now
        return rates


class ThrottledLog:
    """Logs the first event of each kind at once, then at most once per interval with a count."""

    def __init__(self, logger: logging.Logger, interval_s: float = 5.0,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self._logger = logger
        self._interval = interval_s
        self._clock = clock
        self._next: dict[Hashable, float] = {}
        self._suppressed: Counter[Hashable] = Counter()

    def warning(self, key: Hashable, message: str) -> None:
        now = self._clock()
        if now < self._next.get(key, float("-inf")):
            self._suppressed[key] += 1
            return
        extra = self._suppressed.pop(key, 0)
        suffix = f" ({extra} more since the last report)" if extra else ""
        self._logger.warning("%s%s", message, suffix)
        self._next[key] = now + self._interval
