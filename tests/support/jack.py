"""A real JACK server (dummy backend, clocked in real time) for tests that capture audio."""

from __future__ import annotations

import os
import subprocess
from dataclasses import dataclass
from pathlib import Path

from support.processes import wait_for

SAMPLE_RATE = 44100
PERIOD = 441  # 10 ms JACK cycles; PortAudio assembles 1764-frame blocks from four of them
# jackd's SCHED_FIFO priority (its clients get 5 less). Above the Piper driver's 48-50, whose
# tests and benches share these machines: a starved dummy driver restarts its clock late (no
# frames exist for the time it missed), which the capture node rightly reports as a gap.
PRIORITY = 70
# Synchronous mode (-S): each cycle waits for the clients, so a client stalled past its period
# (these virtual machines stop both CPUs for 10-200 ms now and then) delays the cycle instead
# of losing it; in the default asynchronous mode the server moves on and the client misses it.
SYNC = True


@dataclass
class JackServer:
    name: str
    process: subprocess.Popen | None = None
    priority: int = PRIORITY
    period: int = PERIOD
    sync: bool = SYNC
    log_path: Path | None = None  # jackd's output (xrun reports), else discarded

    def start(self) -> None:
        log = open(self.log_path, "w") if self.log_path else subprocess.DEVNULL
        self.process = subprocess.Popen(
            [
                "jackd",
                "-n",
                self.name,
                "-P",
                str(self.priority),
                *(["-S"] if self.sync else []),
                "-d",
                "dummy",
                "-r",
                str(SAMPLE_RATE),
                "-p",
                str(self.period),
                "-C",
                "2",
                "-P",
                "2",
            ],
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        if self.log_path:
            log.close()  # the child keeps its own descriptor
        env = {**os.environ, "JACK_DEFAULT_SERVER": self.name, "JACK_NO_START_SERVER": "1"}
        wait_for(
            lambda: (
                subprocess.run(["jack_lsp"], env=env, capture_output=True, text=True).stdout.count(
                    "system:capture"
                )
                == 2
            ),
            10,
            f"JACK server '{self.name}'",
        )

    def stop(self) -> None:
        """SIGTERM: clients see the server vanish. (A SIGKILLed jackd leaves its registration in
        /dev/shm, and JACK refuses new servers once a handful are registered.)"""
        if self.process and self.process.poll() is None:
            self.process.terminate()
            self.process.wait(timeout=10)
        for stale in Path("/dev/shm").glob(f"jack*_{self.name}_*"):  # left by clients
            stale.unlink(missing_ok=True)
