"""Optional SCHED_FIFO priority for the driver's two time-critical threads.

On a busy machine a thread holding the GIL can be preempted by other processes; a real-time
control thread then waits for it anyway. So the receive thread (which holds the GIL most) gets
the priority just below the control thread's, and neither can be starved by ordinary processes.
"""
from __future__ import annotations

import logging
import os

log = logging.getLogger(__name__)


def use_realtime_priority(priority: int, thread: str) -> bool:
    """Put the calling thread under SCHED_FIFO at ``priority`` (0: leave it); False if refused."""
    if priority <= 0:
        return False
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (PermissionError, OSError) as e:
        log.warning("cannot give the %s thread SCHED_FIFO priority %d (%s); it runs with normal "
                    "priority (grant CAP_SYS_NICE or an rtprio limit to fix)", thread, priority, e)
        return False
    return True
