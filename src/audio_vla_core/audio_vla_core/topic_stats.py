"""Per-topic arrival statistics: counts, rates, bandwidth and the longest gap."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field


@dataclass
class TopicStats:
    """Arrival bookkeeping for one topic; times are seconds on one monotonic clock."""

    window_s: float = 2.0
    count: int = 0
    total_bytes: int = 0
    first: float | None = None
    last: float | None = None
    max_gap_s: float = 0.0
    _recent: deque[float] = field(default_factory=deque, repr=False)

    def add(self, now: float, size: int) -> None:
        if self.last is not None:
            self.max_gap_s = max(self.max_gap_s, now - self.last)
        if self.first is None:
            self.first = now
        self.last = now
        self.count += 1
        self.total_bytes += size
        self._recent.append(now)
        while self._recent and now - self._recent[0] > self.window_s:
            self._recent.popleft()

    def mean_rate(self) -> float:
        """Messages per second between the first and the last arrival."""
        if self.count < 2 or self.last == self.first:
            return 0.0
        return (self.count - 1) / (self.last - self.first)

    def recent_rate(self, now: float) -> float:
        """Messages per second over the last ``window_s`` seconds before ``now``."""
        recent = [t for t in self._recent if now - t <= self.window_s]
        return len(recent) / self.window_s if recent else 0.0

    def mean_bandwidth(self) -> float:
        """Bytes per second between the first and the last arrival."""
        if self.count < 2 or self.last == self.first:
            return 0.0
        return self.total_bytes * (self.count - 1) / self.count / (self.last - self.first)

    def summary(self, now: float) -> dict[str, float | int]:
        return {
            "count": self.count,
            "mean_rate_hz": round(self.mean_rate(), 3),
            "recent_rate_hz": round(self.recent_rate(now), 3),
            "bandwidth_bytes_per_s": round(self.mean_bandwidth(), 1),
            "max_gap_s": round(self.max_gap_s, 4),
            "first_seen_s": None if self.first is None else round(self.first, 4),
        }
