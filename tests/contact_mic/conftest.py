"""Fixtures for contact-microphone tests."""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator

import pytest

from support.jack import JackServer


@pytest.fixture
def jack_server(monkeypatch: pytest.MonkeyPatch, ros_env: dict[str, str]) -> Iterator[JackServer]:
    if shutil.which("jackd") is None:
        pytest.fail("jackd is not installed; `make setup` installs jackd2 (requirements/apt.txt)")
    server = JackServer(f"audiovla_test{os.getpid()}")
    server.start()
    # Clients must never start a server of their own (JACK's default when none is running).
    monkeypatch.setenv("JACK_DEFAULT_SERVER", server.name)
    monkeypatch.setenv("JACK_NO_START_SERVER", "1")
    ros_env.update(JACK_DEFAULT_SERVER=server.name, JACK_NO_START_SERVER="1")
    yield server
    server.stop()
    ros_env.pop("JACK_DEFAULT_SERVER", None)
    ros_env.pop("JACK_NO_START_SERVER", None)
