"""Chunk executor timing: period error and lateness of 25 Hz points, idle and with both cores busy.

The driver (arm + control loop) runs in this process; the simulated arm runs as ``piper-sim``
in another process on an SLCAN pty, as a real arm sits behind its adapter. One long chunk of
25 Hz points is played; for every point we take the time the control thread sent it and the
time the simulated arm received it. "Loaded" means two extra processes spinning on the two
cores. Each condition is run with normal scheduling and with the control thread at SCHED_FIFO
priority 50, the receive thread at 49 (``realtime_priority`` parameter), in the same run, so
the rows compare directly. "at arm" is when piper-sim (run at SCHED_FIFO 40 so that, like
hardware, it keeps time under load) read the frame from its pty.

Run: .venv/bin/python bench/piper_driver/bench_executor.py [seconds per condition, default 10]
"""
from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import busy_processes, percentile, stop

from piper_driver.arm import BusConfig, PiperArm
from piper_driver.chunk_executor import ChunkExecutor, ExecutorConfig
from piper_driver.control_loop import ControlLoop
from piper_driver.limits import JOINT_NAMES

PERIOD = 0.04


def lateness(t: float, stamp: float) -> float:
    """ms after the due time of the point nearest to t."""
    return (t - stamp - round((t - stamp) / PERIOD) * PERIOD) * 1e3


def run(seconds: float, loaded: bool, priority: int) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        path, trace = Path(tmp) / "piper", Path(tmp) / "trace.csv"
        sim = subprocess.Popen([str(Path(sys.executable).parent / "piper-sim"), "--slcan",
                                str(path), "--enabled", "--trace", str(trace),
                                "--realtime-priority", "40"],
                               stdout=subprocess.DEVNULL)
        load = []
        try:
            while not path.exists():
                time.sleep(0.05)
            arm = PiperArm(BusConfig(interface="slcan", channel=str(path),
                                     realtime_priority=max(priority - 1, 0)))
            loop = ControlLoop(arm, ChunkExecutor(ExecutorConfig()), realtime_priority=priority)
            with arm, loop:
                while arm.latest is None:
                    time.sleep(0.05)
                loop.enable()
                load = busy_processes(2) if loaded else []
                time.sleep(0.5)
                n = round(seconds / PERIOD)
                stamp = time.time() + 0.2
                point = [0.0, 0.5, -0.5, 0.0, 0.0, 0.0, 0.02]
                loop.submit_chunk(JOINT_NAMES, [k * PERIOD for k in range(n)], [point] * n, stamp)
                time.sleep(seconds + 0.5)
                sent = [t for t in loop.send_times if stamp - 1e-4 <= t < stamp + n * PERIOD]
        finally:
            stop(load)
            sim.terminate()
            sim.wait()
        received = [float(line.split(",")[0]) for line in trace.read_text().splitlines()
                    if ",155," in line]
        sent_points = len(sent)
    received = [t for t in received if stamp - 1e-4 <= t < stamp + n * PERIOD + 0.1]
    period_err = [abs(b - a - PERIOD) * 1e3 for a, b in zip(sent, sent[1:], strict=False)]
    late = [lateness(t, stamp) for t in sent]
    at_arm = [lateness(t, stamp) for t in received]
    return {"points": n, "sent": sent_points, "p50": percentile(period_err, 0.5),
            "p99": percentile(period_err, 0.99), "max": max(period_err),
            "late_p50": percentile(late, 0.5), "late_p99": percentile(late, 0.99),
            "arm_p50": percentile(at_arm, 0.5), "arm_p99": percentile(at_arm, 0.99)}


def main() -> None:
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
    print(f"25 Hz chunk points for {seconds:g} s per condition (period errors and lateness in ms)")
    print(f"{'condition':<34}{'sent':>9}{'period p50':>12}{'p99':>8}{'max':>8}"
          f"{'late p50':>10}{'p99':>8}{'at arm p50':>12}{'p99':>8}")
    for loaded in (False, True):
        for priority in (0, 50):
            r = run(seconds, loaded, priority)
            name = f"{'both cores busy' if loaded else 'idle'}, " \
                   f"{'SCHED_FIFO 50' if priority else 'normal priority'}"
            print(f"{name:<34}{r['sent']:>4}/{r['points']:<4}{r['p50']:>12.3f}{r['p99']:>8.3f}"
                  f"{r['max']:>8.2f}{r['late_p50']:>10.3f}{r['late_p99']:>8.3f}"
                  f"{r['arm_p50']:>12.3f}{r['arm_p99']:>8.3f}", flush=True)


if __name__ == "__main__":
    main()
