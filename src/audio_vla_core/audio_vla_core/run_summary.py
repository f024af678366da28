"""What a closed-loop run achieved, from what the graph publishes anyway: the action chunks,
the driver's and the policy's /diagnostics, and TCR scores.

The executed action rate is the growth of the driver's cumulative ``sent_chunk`` counter
(arm commands taken from a chunk) from its first report after execution began to its last
before the last chunk ran out, timed by the reports' header stamps. It counts what reached the
arm rather than what the policy published; a stall while chunks should have been running
counts against it, the shutdown after the policy stopped does not. Counters are kept per
``hardware_id`` (the driver's bus and channel), so a second arm or a stray driver on the same
ROS domain never mixes into the figure; the arm that executed the most is reported. A
simulator's reports add its slowest real-time factor and its largest lag behind the wall clock,
the usual reason for stale observations in simulation.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

DRIVER_STATUS = "piper_driver: arm"
POLICY_STATUS_SUFFIX = ": policy"
SIM_STATUS_SUFFIX = ": workcell"


@dataclass
class _Counter:
    """A cumulative counter sampled at report times, since its node last (re)started."""

    samples: list[tuple[float, int]] = field(default_factory=list)

    def add(self, t: float, value: int) -> None:
        if self.samples and value < self.samples[-1][1]:  # the node restarted
            self.samples = []
        self.samples.append((t, value))

    def window(self, start: float, end: float) -> tuple[float, int] | None:
        """Seconds and growth from the first report at or after ``start`` to the last at or
        before ``end``."""
        inside = [s for s in self.samples if start <= s[0] <= end]
        if len(inside) < 2:
            return None
        return inside[-1][0] - inside[0][0], inside[-1][1] - inside[0][1]

    @property
    def started(self) -> float | None:
        """The first report after the counter began to grow."""
        base = self.samples[0][1] if self.samples else 0
        return next((t for t, value in self.samples if value > base), None)

    @property
    def last_growth(self) -> float:
        """The last report in which the counter had grown since the one before."""
        pairs = zip(self.samples, self.samples[1:], strict=False)
        return max((b[0] for a, b in pairs if b[1] > a[1]), default=-math.inf)

    @property
    def total(self) -> int:
        return self.samples[-1][1] - self.samples[0][1] if self.samples else 0


@dataclass
class _Arm:
    executed: _Counter = field(default_factory=_Counter)
    holds: _Counter = field(default_factory=_Counter)

    def add(self, stamp_s: float, values: Mapping[str, str]) -> None:
        self.executed.add(stamp_s, int(values.get("sent_chunk", 0)))
        self.holds.add(stamp_s, int(values.get("sent_hold", 0)))

    def executing(self, end: float) -> tuple[float | None, int, int]:
        """Executed actions per second, executed actions and hold ticks, from the first report
        after execution began to the last one before ``end``, or before the driver stopped
        executing (it may report once more as it shuts down)."""
        start, end = self.executed.started, min(end, self.executed.last_growth)
        executed = None if start is None else self.executed.window(start, end)
        holds = None if start is None else self.holds.window(start, end)
        rate = executed[1] / executed[0] if executed and executed[0] > 0 else None
        return rate, self.executed.total, holds[1] if holds else 0


@dataclass
class RunSummary:
    chunk_delays_s: list[float] = field(default_factory=list)
    chunk_times: list[float] = field(default_factory=list)
    arms: dict[str, _Arm] = field(default_factory=dict)
    policy: dict[str, str] = field(default_factory=dict)
    policy_message: str = ""
    sim_rtf_min: float | None = None
    sim_lag_max_s: float | None = None
    tcr: dict[str, object] | None = None
    # When the last chunk ran out (None: no chunk yet): driver reports after it (the policy
    # has stopped, the driver holds while the run shuts down) are not part of the executed rate.
    execution_end: float | None = None

    def add_chunk(self, received_s: float, observation_stamp_s: float,
                  horizon_s: float = 0.0) -> None:
        """A chunk whose last point is due ``horizon_s`` after its observation."""
        self.chunk_times.append(received_s)
        self.chunk_delays_s.append(received_s - observation_stamp_s)
        end = observation_stamp_s + horizon_s
        self.execution_end = end if self.execution_end is None else max(self.execution_end, end)

    def add_status(self, name: str, stamp_s: float, message: str,
                   values: Mapping[str, str], hardware_id: str = "") -> None:
        if name == DRIVER_STATUS:
            self.arms.setdefault(hardware_id, _Arm()).add(stamp_s, values)
        elif name.endswith(POLICY_STATUS_SUFFIX):
            self.policy = dict(values)
            self.policy_message = message
        elif name.endswith(SIM_STATUS_SUFFIX):
            rtf, lag = _number(values.get("real_time_factor")), _number(values.get("lag_s"))
            if rtf is not None:
                self.sim_rtf_min = rtf if self.sim_rtf_min is None else min(self.sim_rtf_min, rtf)
            if lag is not None:
                self.sim_lag_max_s = lag if self.sim_lag_max_s is None else max(
                    self.sim_lag_max_s, lag)

    def _arm(self) -> _Arm:
        """The arm that executed the most chunk actions (an empty one if no driver reported)."""
        return max(self.arms.values(), key=lambda a: a.executed.total, default=_Arm())

    def add_tcr(self, task: str, tcr: float, progress: float, target: float, final: bool) -> None:
        self.tcr = {"task": task, "tcr": tcr, "progress": progress, "target": target,
                    "final": final}

    def as_dict(self) -> dict[str, object]:
        delays = np.array(self.chunk_delays_s) * 1e3
        times = self.chunk_times
        chunk_rate = ((len(times) - 1) / (times[-1] - times[0])
                      if len(times) > 1 and times[-1] > times[0] else None)
        rate, executed, holds = self._arm().executing(
            math.inf if self.execution_end is None else self.execution_end)
        return {
            "chunks": len(times),
            "chunk_rate_hz": chunk_rate,
            "observation_to_chunk_p50_ms": _percentile(delays, 50),
            "observation_to_chunk_p99_ms": _percentile(delays, 99),
            "executed_action_rate_hz": rate,
            "executed_actions": executed,
            "hold_ticks": holds,
            "arms_reporting": len(self.arms),
            "inference_p50_ms": _number(self.policy.get("latency_p50_ms")),
            "inference_p99_ms": _number(self.policy.get("latency_p99_ms")),
            "observation_age_max_ms": _number(self.policy.get("observation_age_max_ms")),
            "refusals": _number(self.policy.get("refusals")),
            "waiting_ticks": _number(self.policy.get("waiting_ticks")),
            "policy_status": self.policy_message,
            "sim_real_time_factor_min": self.sim_rtf_min,
            "sim_lag_max_s": self.sim_lag_max_s,
            "tcr": self.tcr,
        }

    def lines(self) -> list[str]:
        d = self.as_dict()
        tcr = d["tcr"]
        return [
            f"chunks produced          {d['chunks']} ({_fmt(d['chunk_rate_hz'], '.2f', ' Hz')})",
            f"executed action rate     {_fmt(d['executed_action_rate_hz'], '.2f', ' Hz')} "
            f"({d['executed_actions']} chunk actions, {d['hold_ticks']} hold ticks since)",
            f"inference latency        p50 {_fmt(d['inference_p50_ms'], '.1f', ' ms')}, "
            f"p99 {_fmt(d['inference_p99_ms'], '.1f', ' ms')}",
            f"observation -> chunk     p50 {_fmt(d['observation_to_chunk_p50_ms'], '.1f', ' ms')}, "
            f"p99 {_fmt(d['observation_to_chunk_p99_ms'], '.1f', ' ms')}",
            f"observation age          max {_fmt(d['observation_age_max_ms'], '.1f', ' ms')}",
            f"refused observations     {_fmt(d['refusals'], '.0f', '')} "
            f"(policy: {d['policy_status'] or 'no report'})",
            *([] if d["sim_real_time_factor_min"] is None else [
                f"simulator                real-time factor min "
                f"{d['sim_real_time_factor_min']:.2f}, lag max "
                f"{_fmt(d['sim_lag_max_s'], '.3f', ' s')}"]),
            "TCR                      "
            + ("no scorer in this run" if tcr is None else
               f"{tcr['tcr']:.2f} ({tcr['task']}: {tcr['progress']:g} of {tcr['target']:g}"
               f"{', final' if tcr['final'] else ', live'})"),
        ]


def _percentile(values: np.ndarray, q: float) -> float | None:
    return float(np.percentile(values, q)) if values.size else None


def _number(text: str | None) -> float | None:
    try:
        return float(text) if text is not None else None
    except ValueError:
        return None


def _fmt(value: float | None, spec: str, unit: str) -> str:
    return "n/a" if value is None else f"{value:{spec}}{unit}"
