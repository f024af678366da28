"""Highest joint-command rate the driver sustains, against the vendor SDK in the same run.

Both talk to the same kind of ``piper-sim --slcan`` process; a "command" is what moves the arm
to a new joint + gripper target: 0x151 mode, 0x155-0x157 joints, 0x159 gripper (5 frames) for
both. The rate is counted where it matters, at the simulated arm (0x155 frames received/s).

* driver: the control loop holding a setpoint at ``rate_hz`` from 25 to 2000 (SCHED_FIFO 50),
  paced, with the p99 period error of its sends;
* vendor SDK: ``MotionCtrl_2 + JointCtrl + GripperCtrl`` in an unpaced loop as fast as it goes.

A pty has no bit timing, so both can exceed what a real 1 Mbit/s bus carries: about 8,000
8-byte frames/s, of which the arm's feedback takes ~2,860, leaving ~1,000 five-frame commands/s.

Run: .venv/bin/python bench/piper_driver/bench_control_rate.py
"""
from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

from _common import percentile
from piper_sdk import C_PiperInterface_V2

from piper_driver.arm import BusConfig, PiperArm
from piper_driver.chunk_executor import ChunkExecutor, ExecutorConfig
from piper_driver.control_loop import ControlLoop
from piper_driver.limits import JOINT_NAMES

WINDOW_S = 4.0
REPORTED_SDK_HZ = 90.0


@contextmanager
def simulated_arm():
    with tempfile.TemporaryDirectory() as tmp:
        path, trace = Path(tmp) / "piper", Path(tmp) / "trace.csv"
        sim = subprocess.Popen([str(Path(sys.executable).parent / "piper-sim"), "--slcan",
                                str(path), "--enabled", "--trace", str(trace),
                                "--realtime-priority", "40"],
                               stdout=subprocess.DEVNULL)
        try:
            while not path.exists():
                time.sleep(0.05)
            yield path, trace
        finally:
            sim.terminate()
            sim.wait()


def arm_rate(trace: Path, t0: float, t1: float) -> float:
    times = [float(line.split(",")[0]) for line in trace.read_text().splitlines()
             if ",155," in line]
    return sum(t0 <= t < t1 for t in times) / (t1 - t0)


def driver(rate_hz: float) -> tuple[float, float]:
    with simulated_arm() as (path, trace):
        arm = PiperArm(BusConfig(interface="slcan", channel=str(path), realtime_priority=49))
        loop = ControlLoop(arm, ChunkExecutor(ExecutorConfig(rate_hz=rate_hz)),
                           realtime_priority=50)
        with arm, loop:
            while arm.latest is None:
                time.sleep(0.05)
            loop.enable()
            loop.submit_joint_command(JOINT_NAMES, [0.2, 0.6, -0.6, 0.1, 0.1, 0.1, 0.03])
            time.sleep(0.5)
            t0 = time.time()
            time.sleep(WINDOW_S)
            t1 = time.time()
            sent = [t for t in loop.send_times if t0 <= t < t1]
        periods = [abs(b - a - 1 / rate_hz) * 1e3 for a, b in zip(sent, sent[1:], strict=False)]
        return arm_rate(trace, t0, t1), percentile(periods, 0.99)


def vendor_sdk() -> float:
    with simulated_arm() as (path, trace):
        piper = C_PiperInterface_V2(str(path), judge_flag=False, can_auto_init=False)
        piper.CreateCanBus(str(path), bustype="slcan", expected_bitrate=1_000_000,
                           judge_flag=False)
        piper.ConnectPort()
        try:
            piper.EnableArm(7)
            t0 = time.time()
            while time.time() - t0 < WINDOW_S:
                piper.MotionCtrl_2(0x01, 0x01, 100, 0x00)
                piper.JointCtrl(11459, 34377, -34377, 5730, 5730, 5730)
                piper.GripperCtrl(30000, 1000, 0x01, 0)
            t1 = time.time()
        finally:
            piper.DisconnectPort()
        time.sleep(0.3)
        return arm_rate(trace, t0, t1)


def main() -> None:
    sdk = vendor_sdk()
    print(f"vendor SDK, unpaced loop over the pty: {sdk:.0f} commands/s at the arm "
          f"(reported on hardware: ~{REPORTED_SDK_HZ:.0f} Hz)")
    print(f"{'driver rate_hz':>15}{'at arm /s':>11}{'p99 period err ms':>19}{'x 90 Hz':>9}")
    for rate in (25.0, 100.0, 250.0, 500.0, 1000.0, 2000.0):
        achieved, p99 = driver(rate)
        print(f"{rate:>15.0f}{achieved:>11.1f}{p99:>19.3f}{achieved / REPORTED_SDK_HZ:>9.1f}",
              flush=True)


if __name__ == "__main__":
    main()
