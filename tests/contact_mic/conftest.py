"""Fixtures for contact-microphone tests."""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from pathlib import Path

import pytest

from support.jack import JackServer


@pytest.fixture
def jack_server(
    monkeypatch: pytest.MonkeyPatch, ros_env: dict[str, str], tmp_path: Path
) -> Iterator[JackServer]:
    if shutil.which("jackd") is None:
        pytest.fail("jackd is not installed; `make setup` installs jackd2 (requirements/apt.txt)")
    log = tmp_path / "jackd.log"
    server = JackServer(f"audiovla_test{os.getpid()}", log_path=log)
    server.start()
    # Clients must never start a server of their own (JACK's default when none is running).
    monkeypatch.setenv("JACK_DEFAULT_SERVER", server.name)
    monkeypatch.setenv("JACK_NO_START_SERVER", "1")
    ros_env.update(JACK_DEFAULT_SERVER=server.name, JACK_NO_START_SERVER="1")
    yield server
    server.stop()
    xruns = [line for line in log.read_text(errors="replace").splitlines() if "XRun" in line]
    if xruns:  # shown with a failing test's output
        print(f"----- jackd reported {len(xruns)} xruns -----", *xruns[:20], sep="\n")
    ros_env.pop("JACK_DEFAULT_SERVER", None)
    ros_env.pop("JACK_NO_START_SERVER", None)
