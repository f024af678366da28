"""What the driver reports on /diagnostics: one status with level, summary and key/values."""
from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import IntEnum

from piper_driver.arm import PiperArm
from piper_driver.control_loop import ControlLoop
from piper_driver.protocol import ArmStatusCode, CtrlMode, frame_type


class Level(IntEnum):  # the values of diagnostic_msgs/DiagnosticStatus
    OK = 0
    WARN = 1
    ERROR = 2


@dataclass
class Report:
    level: Level
    message: str
    values: dict[str, str] = field(default_factory=dict)


def _name(kind: type[IntEnum], value: int) -> str:
    try:
        return kind(value).name
    except ValueError:
        return f"0x{value:02X}"


def _id_name(can_id: int) -> str:
    cls = frame_type(can_id)
    return f"0x{can_id:03X} {cls.__name__}" if cls else f"0x{can_id:03X}"


class DiagnosticsReporter:
    """Builds a report per period; warnings are about what changed since the previous one."""

    def __init__(self, arm: PiperArm, loop: ControlLoop | None, stale_after_s: float) -> None:
        self.arm = arm
        self.loop = loop
        self.stale_after_s = stale_after_s
        self._previous_bad: dict[str, int] = {}

    def report(self) -> Report:
        arm = self.arm
        values: dict[str, str] = {
            "connected": str(arm.connected), "connections": str(arm.generation),
            "faults": str(arm.faults), "last_error": arm.last_error,
            "error_frames": str(arm.error_frames), "link_errors": str(arm.link_errors),
            "tx_frames": str(arm.tx_frames), "tx_refused": str(arm.tx_refused),
            "cycles_restarted": str(arm.feedback.restarted_cycles),
            "motors_enabled": str(arm.feedback.enabled),
            "teleop_active": str(arm.teleop_active()), "leader_frames": str(arm.leader.frames),
            "callback_errors": str(arm.callback_errors),
        }
        status = arm.feedback.status
        if status is not None:
            values["ctrl_mode"] = _name(CtrlMode, status.ctrl_mode)
            values["arm_status"] = _name(ArmStatusCode, status.arm_state)
        for can_id, rate in sorted(arm.counters.rates().items()):
            values[f"rate_hz {_id_name(can_id)}"] = f"{rate:.1f}"
        # other threads add keys to these counters: iterate over copies
        bad = {f"unknown {_id_name(i)}": n for i, n in dict(arm.counters.unknown).items()}
        bad |= {f"malformed {_id_name(i)}": n for i, n in dict(arm.counters.malformed).items()}
        bad["link_errors"] = arm.link_errors
        if self.loop is not None:
            executor = self.loop.executor
            counters = dict(executor.counters)
            values |= {"executor_mode": executor.mode, "armed": str(executor.armed),
                       "send_failures": str(self.loop.send_failures)}
            values |= {k: f"{v:.2f}" for k, v in self.loop.timing().items()}
            values |= {k: str(v) for k, v in sorted(counters.items())}
            bad |= {k: v for k, v in counters.items() if k.startswith("rejected_")}
        values |= {k: str(v) for k, v in sorted(bad.items())}
        return self._judge(values, bad)

    def _judge(self, values: dict[str, str], bad: Mapping[str, int]) -> Report:
        arm = self.arm
        new = {k: n - self._previous_bad.get(k, 0) for k, n in bad.items()
               if n > self._previous_bad.get(k, 0)}
        self._previous_bad = dict(bad)
        sample = arm.latest
        age = time.monotonic() - sample.received if sample is not None else math.inf
        values["feedback_age_s"] = f"{age:.3f}"
        if not arm.connected:
            return Report(Level.ERROR, f"bus down: {arm.last_error or 'not open yet'}", values)
        if age > self.stale_after_s:
            return Report(Level.WARN, f"no joint feedback for {age:.2f} s", values)
        if values.get("arm_status", "NORMAL") != "NORMAL":
            return Report(Level.WARN, f"arm reports {values['arm_status']}", values)
        if new:
            summary = ", ".join(f"{n} {k}" for k, n in sorted(new.items()))
            return Report(Level.WARN, f"since last report: {summary}", values)
        return Report(Level.OK, "connected, feedback fresh", values)
