"""Which recorded message belongs to which 25 Hz step: the exact rules, as array functions.

Every stream is placed by its header stamps (capture time), never by MCAP log time (receive
time). A step at time t sees, per stream, the newest message stamped at or before t, which is
what a policy running live at t would have.
"""

from __future__ import annotations

import numpy as np


def latest_at_or_before(stamps: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Per time, the index of the newest of the sorted ``stamps`` that is <= it (-1: none)."""
    return np.searchsorted(stamps, times, side="right") - 1


def step_count(start_ns: int, end_ns: int, step_ns: int) -> int:
    """Steps at ``start + k * step`` that fall within ``[start, end]`` (0 when end < start)."""
    return 0 if end_ns < start_ns else (end_ns - start_ns) // step_ns + 1


def chunk_rows(step: int, steps: int, chunk: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows of an episode's per-step table that form the action chunk of ``step``.

    Returns ``(rows [chunk], mask [chunk])``: steps past the episode's last step repeat the
    last row and are masked out (False), so the loss ignores them.
    """
    wanted = np.arange(step, step + chunk)
    return np.minimum(wanted, steps - 1), wanted < steps
