"""Fixtures shared by every test: an isolated ROS graph, managed child processes, a probe node."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

sys.path.insert(0, str(Path(__file__).parent))

from support.graph import GraphProbe  # noqa: E402
from support.processes import ManagedProcess  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
VENV_BIN = Path(sys.executable).parent

# Property tests: reproducible (derandomized, no example database) and free of wall-clock
# deadlines, which a loaded 2-core runner would miss; a few seconds in all.
settings.register_profile(
    "suite", derandomize=True, database=None, deadline=None, max_examples=200,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "suite"))

# One private DDS domain per test session, localhost only, so parallel runs never meet.
# Domains above 101 map to ports in the ephemeral range, where they can clash with other sockets.
DOMAIN_ID = 1 + os.getpid() % 100


@pytest.fixture(scope="session")
def ros_env() -> dict[str, str]:
    """Environment for node processes: private domain, localhost discovery, unbuffered logs."""
    env = dict(os.environ)
    env.update(
        ROS_DOMAIN_ID=str(DOMAIN_ID),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        PYTHONUNBUFFERED="1",
        RCUTILS_COLORIZED_OUTPUT="0",
        PATH=f"{VENV_BIN}{os.pathsep}{env.get('PATH', '')}",
    )
    env.pop("FASTRTPS_DEFAULT_PROFILES_FILE", None)
    return env


@pytest.fixture(autouse=True)
def _isolated_graph(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("ROS_DOMAIN_ID", str(DOMAIN_ID))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


@pytest.fixture
def spawn(ros_env: dict[str, str], tmp_path: Path) -> Iterator:
    """``spawn(cmd, name=...)`` starts a process that is always killed at teardown.

    On failure the captured output of every spawned process is printed by pytest.
    """
    started: list[ManagedProcess] = []

    def _spawn(cmd: list[str], name: str | None = None, env: dict[str, str] | None = None):
        name = name or Path(cmd[0]).name
        proc = ManagedProcess(name, cmd, tmp_path / f"{name}-{len(started)}.log", env or ros_env)
        started.append(proc)
        return proc

    yield _spawn
    for proc in reversed(started):
        proc.stop()
    for proc in started:
        print(f"----- output of {proc.name} (exit {proc.popen.returncode}) -----")
        print(proc.output()[-4000:])


@pytest.fixture
def probe() -> Iterator[GraphProbe]:
    """An rclpy node in the test process on the session's private domain."""
    p = GraphProbe(DOMAIN_ID)
    yield p
    p.close()
