"""Runs a profile's nodes as child processes: prefixed logs, crash reports, respawn, shutdown.

Each node runs in its own process group, so a shutdown reaches whatever the node started and
the terminal's Ctrl-C is delivered once, by us: SIGINT first (rclpy shuts down cleanly), SIGTERM
after 3 s, SIGKILL at 4.5 s, so `up` is always gone within 5 s.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

import yaml

from audio_vla_core.dds import apply_default_profile
from audio_vla_core.launch.executables import resolve_executable
from audio_vla_core.launch.profile import NodeSpec, Profile

TAIL_LINES = 20
SIGINT_GRACE_S = 3.0
SIGTERM_GRACE_S = 1.5
POLL_S = 0.05


@dataclass
class _Child:
    spec: NodeSpec
    cmd: list[str]
    env: dict[str, str]
    popen: subprocess.Popen | None = None
    started: float = 0.0
    respawns: int = 0
    restart_at: float | None = None
    tail: deque[str] = field(default_factory=lambda: deque(maxlen=TAIL_LINES))
    reader: threading.Thread | None = None


def node_environment(profile: Profile, spec: NodeSpec, base: Mapping[str, str]) -> dict[str, str]:
    """The caller's environment wins over the profile's defaults; a node's own entries win over
    both. Every node gets the packaged DDS profile unless one was chosen."""
    env = dict(base)
    for key, value in profile.environment.items():
        env.setdefault(key, value)
    env.update(spec.environment)
    apply_default_profile(env)
    env["PYTHONUNBUFFERED"] = "1"
    env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    return env


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}{'' if n == 1 else 's'}"


def describe_exit(code: int) -> str:
    if code < 0:
        try:
            return f"was killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"was killed by signal {-code}"
    return f"exited with code {code}"


class Supervisor:
    def __init__(
        self, profile: Profile, out: TextIO = sys.stdout, base_env: Mapping[str, str] | None = None
    ) -> None:
        self.profile = profile
        self._out = out
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._stop_reason = ""
        # The profile's file name may be as long as a name can be: shortened for the folder's.
        self._run_dir = Path(tempfile.mkdtemp(prefix=f"audio-vla-{profile.name[:64]}-"))
        env = os.environ if base_env is None else base_env
        # Resolve every executable before starting anything: a missing one starts nothing.
        self._children = []
        for spec in (s.with_run_dir(self._run_dir) for s in profile.nodes):
            params = self._run_dir / f"{spec.name}.params.yaml"
            params.write_text(yaml.safe_dump(spec.params_document(), sort_keys=False))
            cmd = [resolve_executable(spec), *spec.command_args(params)]
            self._children.append(_Child(spec, cmd, node_environment(profile, spec, env)))
        self._width = max(len(s.name) for s in profile.nodes)

    def say(self, text: str) -> None:
        self._emit("up", text)

    def _emit(self, name: str, text: str) -> None:
        with self._lock:
            self._out.write(f"[{name.ljust(self._width)}] {text}\n")
            self._out.flush()

    def request_stop(self, reason: str) -> None:
        if not self._stop.is_set():
            self._stop_reason = reason
            self._stop.set()

    def _start(self, child: _Child) -> None:
        child.popen = subprocess.Popen(
            child.cmd,
            env=child.env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            errors="replace",
            bufsize=1,
            start_new_session=True,
        )
        child.started = time.monotonic()
        child.restart_at = None
        child.reader = threading.Thread(target=self._pump, args=(child, child.popen), daemon=True)
        child.reader.start()

    def _pump(self, child: _Child, popen: subprocess.Popen) -> None:
        assert popen.stdout is not None
        for line in popen.stdout:
            line = line.rstrip("\n")
            child.tail.append(line)
            self._emit(child.spec.name, line)

    def run(self, duration: float | None = None, handle_signals: bool = True) -> int:
        """Start every node and supervise until a signal, ``duration``, `request_stop` or a
        fatal exit. Without ``handle_signals`` (a caller running this in a thread), the caller
        turns its signals into `request_stop`."""
        signals = (signal.SIGINT, signal.SIGTERM) if handle_signals else ()
        previous = {s: signal.signal(s, self._on_signal) for s in signals}
        failed = False
        try:
            t0 = time.monotonic()
            for child in self._children:
                self._start(child)
            self.say(
                f"profile '{self.profile.name}': started {_count(len(self._children), 'node')} "
                f"({', '.join(c.spec.name for c in self._children)})"
            )
            deadline = None if duration is None else t0 + duration
            while not self._stop.wait(POLL_S):
                if deadline is not None and time.monotonic() >= deadline:
                    self.request_stop(f"--duration {duration:g} s reached")
                    break
                failed = self._check_children()
        finally:
            self._shutdown()
            for sig, handler in previous.items():
                signal.signal(sig, handler)
            shutil.rmtree(self._run_dir, ignore_errors=True)
        return 1 if failed else 0

    def _on_signal(self, signum: int, _frame: object) -> None:
        self.request_stop(f"received {signal.Signals(signum).name}")

    def _check_children(self) -> bool:
        """Handle exits; True when a node died for good (the run then stops)."""
        now = time.monotonic()
        for child in self._children:
            if child.popen is None:
                if child.restart_at is not None and now >= child.restart_at:
                    self.say(f"respawning node '{child.spec.name}'")
                    self._start(child)
                continue
            code = child.popen.poll()
            if code is None:
                continue
            if child.reader:
                child.reader.join(timeout=1.0)
            child.popen = None
            ran = now - child.started
            spec = child.spec
            if spec.respawn and child.respawns < spec.max_respawns:
                child.respawns += 1
                child.restart_at = now + spec.respawn_delay
                self.say(
                    f"node '{spec.name}' {describe_exit(code)} after {ran:.1f} s; respawning in "
                    f"{spec.respawn_delay:g} s ({child.respawns}/{spec.max_respawns})"
                )
                continue
            tail = "\n".join(f"    {line}" for line in child.tail) or "    (no output)"
            limit = " and used up its respawns" if spec.respawn else ""
            self.say(
                f"node '{spec.name}' {describe_exit(code)} after {ran:.1f} s{limit}; "
                f"its last log lines:\n{tail}"
            )
            self.request_stop(f"node '{spec.name}' died")
            return True
        return False

    def _stop_children(self, running: list[_Child]) -> None:
        """SIGINT, then SIGTERM, then SIGKILL, each after the previous one's grace period."""
        for sig, grace in (
            (signal.SIGINT, SIGINT_GRACE_S),
            (signal.SIGTERM, SIGTERM_GRACE_S),
            (signal.SIGKILL, 1.0),
        ):
            for child in running:
                if child.popen.poll() is None:
                    try:
                        os.killpg(child.popen.pid, sig)
                    except ProcessLookupError:
                        pass
            deadline = time.monotonic() + grace
            while time.monotonic() < deadline and any(c.popen.poll() is None for c in running):
                time.sleep(POLL_S)
            running = [c for c in running if c.popen.poll() is None]
            if not running:
                return
            if sig != signal.SIGKILL:
                self.say(f"{', '.join(c.spec.name for c in running)} ignored {sig.name}")

    def _shutdown(self) -> None:
        running = [c for c in self._children if c.popen is not None and c.popen.poll() is None]
        if self._stop_reason:
            self.say(f"{self._stop_reason}; stopping {_count(len(running), 'node')}")
        t0 = time.monotonic()
        # `stop_last` nodes outlive the others: devices (simulators), so a driver does not
        # report its device lost while it shuts down, and observers (the run summary), so they
        # hear the others' last messages.
        self._stop_children([c for c in running if not c.spec.stop_last])
        self._stop_children([c for c in running if c.spec.stop_last])
        for child in self._children:
            if child.popen is not None:
                # Kill what a node left behind in its group, even after it exited itself.
                try:
                    os.killpg(child.popen.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                if child.reader:
                    child.reader.join(timeout=1.0)
        codes = ", ".join(
            f"{c.spec.name} ({describe_exit(c.popen.returncode)})"
            for c in self._children
            if c.popen is not None
        )
        self.say(
            f"all nodes stopped in {time.monotonic() - t0:.1f} s" + (f": {codes}" if codes else "")
        )
