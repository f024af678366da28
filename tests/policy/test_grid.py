"""Observation times on one grid, whatever the timer's jitter."""

from __future__ import annotations

from audio_vla_core.policy.grid import TickGrid

MS = 1_000_000


def test_late_callbacks_land_on_the_grid_and_never_repeat_a_time() -> None:
    grid = TickGrid(40 * MS)
    fired = [1_000 * MS, 1_043 * MS, 1_081 * MS, 1_139 * MS, 1_141 * MS, 1_240 * MS]
    times = [grid.at(t) for t in fired]
    assert [(t - 1_000 * MS) // MS for t in times] == [0, 40, 80, 120, 160, 240]
