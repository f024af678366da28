"""The control thread: wakes at each due time, asks the executor what to send, sends it.

It runs on its own thread (not a ROS timer) so that deserialising messages or answering services
never delays a tick; it sleeps to absolute due times, so lateness never accumulates. While a
leader arm is active on the bus (teleop) it disarms the executor and sends nothing.
"""
from __future__ import annotations

import logging
import math
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence

from piper_driver.arm import PiperArm
from piper_driver.chunk_executor import Chunk, ChunkExecutor, Command
from piper_driver.commands import chunk_from_trajectory, setpoint_from_joint_state
from piper_driver.errors import CommandRejected
from piper_driver.limits import JOINT_NAMES
from piper_driver.protocol import (
    ALL_MOTORS,
    CtrlMode,
    EmergencyStop,
    Frame,
    GripperCommand,
    MotionCtrl1,
    MotionCtrl2,
    MotorEnable,
    MoveMode,
    joint_command_frames,
)
from piper_driver.realtime import use_realtime_priority
from piper_driver.stats import ThrottledLog

log = logging.getLogger(__name__)

# Executor modes an operator must hear about when they begin (formatted with the feedback age).
_ALARMING = {
    "stale_hold": "joint feedback is %.0f ms old: holding the last measured position; "
                  "chunks and setpoints dropped",
    "no_feedback": "no joint feedback on this connection (%.0f ms): sending nothing",
}


def command_frames(command: Command, speed_percent: int, gripper_effort: float) -> list[Frame]:
    """Joint-mode selection, the three joint target frames and the gripper target, in order."""
    return [MotionCtrl2(CtrlMode.CAN, MoveMode.J, speed_percent),
            *joint_command_frames(command.positions[:6]),
            GripperCommand(command.positions[6], gripper_effort)]


def _percentile(values: Sequence[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))] if ordered else math.nan


class ControlLoop:
    """Owns the executor; every method is safe to call from any thread."""

    def __init__(self, arm: PiperArm, executor: ChunkExecutor, *, speed_percent: int = 100,
                 gripper_effort: float = 1.0, realtime_priority: int = 0,
                 clock: Callable[[], float] = time.time) -> None:
        self.arm = arm
        self.executor = executor
        self.speed_percent = speed_percent
        self.gripper_effort = gripper_effort
        self.realtime_priority = realtime_priority
        self._clock = clock
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.send_times: deque[float] = deque(maxlen=2048)  # ~80 s at 25 Hz
        self.send_failures = 0
        self._throttle = ThrottledLog(log)

    # --- lifecycle -------------------------------------------------------------------------------

    def start(self) -> None:
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="piper-control", daemon=True)
            self._thread.start()

    def close(self) -> None:
        """Stop the thread; safe to call twice. The arm is left as it is (holding its target)."""
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)

    def __enter__(self) -> ControlLoop:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- operator actions ------------------------------------------------------------------------

    def enable(self) -> tuple[bool, str]:
        if self.arm.teleop_active():
            return False, "teleop is active (a leader arm is commanding): the driver must not"
        result = self._send([MotorEnable(ALL_MOTORS, True),
                             MotionCtrl2(CtrlMode.CAN, MoveMode.J, self.speed_percent)],
                            "motors enabled; holding the measured position")
        if result[0]:
            with self._lock:
                self.executor.arm()
            self._wake.set()
        return result

    def disable(self) -> tuple[bool, str]:
        with self._lock:
            self.executor.disarm()
        return self._send([MotorEnable(ALL_MOTORS, False)], "motors disabled")

    def estop(self) -> tuple[bool, str]:
        with self._lock:
            self.executor.disarm()
        return self._send([MotionCtrl1(emergency_stop=EmergencyStop.STOP)],
                          "emergency stop sent; call resume, then enable")

    def resume(self) -> tuple[bool, str]:
        return self._send([MotionCtrl1(emergency_stop=EmergencyStop.RESUME)],
                          "emergency stop released; call enable to command again")

    def _send(self, frames: list[Frame], done: str) -> tuple[bool, str]:
        if self.arm.send(frames):
            return True, done
        return False, f"bus not connected: {self.arm.last_error or 'not open yet'}"

    # --- commands --------------------------------------------------------------------------------

    def submit_chunk(self, names: Sequence[str], offsets: Sequence[float],
                     points: Sequence[Sequence[float]], stamp: float) -> Chunk:
        """Validate and queue an action chunk; raises CommandRejected."""
        with self._lock:
            self._refuse_during_teleop()
            now = self._clock()
            reference = self.executor.reference(self.arm.latest)
            try:
                chunk = chunk_from_trajectory(names, offsets, points, stamp, now, reference,
                                              self.arm.generation)
            except CommandRejected as e:
                raise self._counted(e) from None
            accepted = self.executor.submit_chunk(chunk, now)
        self._wake.set()
        return accepted

    def submit_joint_command(self, names: Sequence[str], positions: Sequence[float]) -> None:
        with self._lock:
            self._refuse_during_teleop()
            reference = self.executor.reference(self.arm.latest)
            try:
                target = setpoint_from_joint_state(names, positions, reference)
            except CommandRejected as e:
                raise self._counted(e) from None
            self.executor.submit_setpoint(target, self.arm.generation)
        self._wake.set()

    def reject(self, reason: str, detail: str) -> CommandRejected:
        """File a rejection found outside the loop (e.g. by the node's mode)."""
        with self._lock:
            return self._counted(CommandRejected(reason, detail))

    def _counted(self, rejection: CommandRejected) -> CommandRejected:
        self.executor.counters[f"rejected_{rejection.reason}"] += 1
        return rejection

    def _refuse_during_teleop(self) -> None:
        if self.arm.teleop_active():
            raise self._counted(CommandRejected("teleop_active",
                                                "a leader arm is commanding the follower"))

    # --- timing ----------------------------------------------------------------------------------

    def timing(self) -> dict[str, float]:
        """Achieved command rate and period error (ms) against the executor period."""
        times = list(self.send_times)
        periods = [b - a for a, b in zip(times, times[1:], strict=False)]
        if not periods:
            return {"rate_hz": 0.0, "period_error_p50_ms": math.nan,
                    "period_error_p99_ms": math.nan}
        errors = [abs(p - self.executor.period) * 1000.0 for p in periods]
        return {"rate_hz": len(periods) / (times[-1] - times[0]),
                "period_error_p50_ms": _percentile(errors, 0.5),
                "period_error_p99_ms": _percentile(errors, 0.99)}

    # --- thread ----------------------------------------------------------------------------------

    def _run(self) -> None:
        use_realtime_priority(self.realtime_priority, "control")
        while not self._stop.is_set():
            with self._lock:
                due = self.executor.next_tick()
            delay = due - self._clock()
            if delay > 0 and self._wake.wait(delay):
                self._wake.clear()
                continue
            if not self._stop.is_set():
                self._tick(due)

    def _tick(self, planned: float) -> None:
        arm = self.arm
        mono = time.monotonic()
        sample = arm.latest
        age = mono - sample.received if sample is not None else math.inf
        with self._lock:
            if self.executor.armed and arm.teleop_active(mono):
                log.warning("leader arm frames on the bus: teleop active, driver disarmed")
                self.executor.counters["disarmed_by_teleop"] += 1
                self.executor.disarm()
            now = self._clock()
            before = self.executor.mode
            command = self.executor.step(now, sample, age, arm.generation, planned)
            after = self.executor.mode
        if after != before and after in _ALARMING:
            log.warning(_ALARMING[after], age * 1000.0)
        if command is None:
            return
        if command.clamped:
            limits = self.executor.config.limits
            joints = ", ".join(f"{JOINT_NAMES[j]} {v:.4f} -> [{limits.lower[j]}, {limits.upper[j]}]"
                               for j, v in command.clamped)
            self._throttle.warning("clamped", f"target outside the joint limits, clamped: {joints}")
        if arm.send(command_frames(command, self.speed_percent, self.gripper_effort),
                    command.generation):
            self.send_times.append(now)
        else:
            self.send_failures += 1

