"""A real JACK server (dummy backend, clocked in real time) for tests that capture audio."""

from __future__ import annotations

import os
import subprocess
from dataclasses import dataclass
from pathlib import Path

from support.processes import wait_for

SAMPLE_RATE = 44100
PERIOD = 441  # 10 ms JACK cycles; PortAudio assembles 1764-frame blocks from four of them


@dataclass
class JackServer:
    name: str
    process: subprocess.Popen | None = None

    def start(self) -> None:
        self.process = subprocess.Popen(
            [
                "jackd",
                "-n",
                self.name,
                "-d",
                "dummy",
                "-r",
                str(SAMPLE_RATE),
                "-p",
                str(PERIOD),
                "-C",
                "2",
                "-P",
                "2",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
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
