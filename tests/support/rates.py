"""Message rates that a stall does not distort."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest

# For an end-to-end run that measures a whole graph's rates on 2 shared cores: a loaded runner
# can starve it for seconds (inference p50 181 ms instead of 36 ms seen), so one rerun; pytest
# reports it as R, and a second miss fails.
WHOLE_GRAPH_RERUN = pytest.mark.flaky(reruns=1)


def fitted_rate(times_s: Sequence[float]) -> float:
    """Messages per second from a line fitted to every arrival time, not the first and last:
    a source that stalls once and catches up in a burst at either end keeps its true rate
    (seen: audio at 26.8/s from first to last arrival)."""
    times = np.asarray(times_s, dtype=float)
    slope = np.polyfit(np.arange(times.size), times - times[0], 1)[0]
    return 1.0 / slope
