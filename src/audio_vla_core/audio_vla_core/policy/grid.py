"""Observation times on one fixed grid (t0 + n * period).

A ROS timer fires a little late, by a different amount each tick. Stamping each observation,
and so each chunk, with the time the callback ran would give every chunk its own phase, and
the driver, which sends each chunk's points at their own times, would send twice whenever a
new chunk's grid falls just after the old one's (26.7 commands/s instead of 25 in the sim
profile). On one grid all chunks share the same point times.
"""

from __future__ import annotations


class TickGrid:
    def __init__(self, period_ns: int) -> None:
        self.period_ns = period_ns
        self._origin: int | None = None
        self._last: int | None = None

    def at(self, now_ns: int) -> int:
        """The grid time nearest ``now_ns``, always after the previous one returned."""
        if self._origin is None:
            self._origin = now_ns
        n = round((now_ns - self._origin) / self.period_ns)
        t = self._origin + n * self.period_ns
        if self._last is not None and t <= self._last:
            t = self._last + self.period_ns
        self._last = t
        return t
