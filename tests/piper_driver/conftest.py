"""Fixtures for the piper_driver tests: piper-sim and the driver node as managed processes."""
from __future__ import annotations

import itertools
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

from piper_driver.protocol import JointCommand, decode_frame
from support.processes import ManagedProcess, wait_for

# The simulated arm keeps hardware-like time on a loaded machine (if SCHED_FIFO is permitted;
# otherwise it warns and runs normally), just below the driver's default threads (50, 49).
SIM_PRIORITY = 40


@dataclass(frozen=True)
class Sent:
    """One frame the simulated arm received from the bus."""

    t: float  # wall clock, comparable with chunk stamps
    can_id: int
    data: bytes


@dataclass
class SimProcess:
    proc: ManagedProcess
    path: Path  # the SLCAN symlink
    trace_path: Path

    def sent(self) -> list[Sent]:
        if not self.trace_path.exists():
            return []
        out = []
        for line in self.trace_path.read_text().splitlines():
            parts = line.split(",")
            if len(parts) == 3:  # a line being written is skipped
                out.append(Sent(float(parts[0]), int(parts[1], 16), bytes.fromhex(parts[2])))
        return out

    def joint_targets(self, can_id: int = 0x156) -> list[tuple[float, float, float]]:
        """(time, first joint, second joint) of each received joint command with ``can_id``."""
        out = []
        for s in self.sent():
            if s.can_id == can_id:
                frame = decode_frame(s.can_id, s.data)
                assert isinstance(frame, JointCommand)
                out.append((s.t, frame.first, frame.second))
        return out


@pytest.fixture
def piper_sim(spawn, tmp_path: Path) -> Callable[..., SimProcess]:
    """``piper_sim(*args, path=None)`` starts ``piper-sim --slcan`` with a trace; waits for it."""
    counter = itertools.count()

    def start(*args: str, path: Path | None = None) -> SimProcess:
        n = next(counter)
        path = path or tmp_path / "piper"
        trace = tmp_path / f"trace-{n}.csv"
        proc = spawn(["piper-sim", "--slcan", str(path), "--trace", str(trace),
                      "--realtime-priority", str(SIM_PRIORITY), *args], name=f"piper-sim-{n}")
        wait_for(lambda: (path.is_symlink() and os.path.exists(os.readlink(path))
                          and trace.exists()) or proc.poll() is not None,
                 10.0, f"{path} to appear", on_fail=proc.output)
        assert proc.poll() is None, proc.output()
        return SimProcess(proc, path, trace)

    return start


@pytest.fixture
def piper_driver(spawn) -> Callable[..., ManagedProcess]:
    """``piper_driver(path, "name:=value", ...)`` starts the node on the SLCAN device at path
    (after ``params_file``, if given: the -p overrides win)."""

    def start(path: Path, *params: str, params_file: Path | None = None) -> ManagedProcess:
        cmd = ["piper_driver_node", "--ros-args"]
        if params_file is not None:
            cmd += ["--params-file", str(params_file)]
        cmd += ["-p", "interface:=slcan", "-p", f"channel:={path}"]
        for p in params:
            cmd += ["-p", p]
        return spawn(cmd, name="piper_driver_node")

    return start
