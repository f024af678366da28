"""Fixtures for the deployment tests: the helper module beside this file, and two hosts on
two subnets joined by a router, made of network namespaces, for the DDS profile."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

# The helper modules beside this file (as the top-level conftest does for tests/support).
sys.path.insert(0, str(Path(__file__).parent))


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, text=True, timeout=10)


@dataclass(frozen=True)
class Host:
    netns: str
    address: str

    def command(self, cmd: list[str]) -> list[str]:
        """``cmd`` run inside this host's network namespace with a /dev/shm of its own, so that
        Fast DDS shared memory cannot join the two hosts: only the network can."""
        return [
            "ip", "netns", "exec", self.netns,
            "unshare", "--mount", "--propagation", "private",
            "sh", "-c", 'mount -t tmpfs -o size=256m avla-shm /dev/shm && exec "$@"', "sh",
            *cmd,
        ]  # fmt: skip


@dataclass(frozen=True)
class RoutedHosts:
    """A robot PC and a GPU server on different subnets, joined by a router that forwards
    unicast only (no multicast routing): the network on which DDS multicast discovery cannot
    find the other host and ROS_STATIC_PEERS has to."""

    robot: Host
    gpu: Host


def _routed_hosts(tag: str, created: list[str]) -> RoutedHosts:
    """Builds the namespaces, appending each to ``created`` as soon as it exists."""
    prefix = f"avla{os.getpid() % 100000}{tag}"
    robot, gpu, router = f"{prefix}r", f"{prefix}g", f"{prefix}x"
    for ns in (robot, gpu, router):
        _ip("netns", "add", ns)
        created.append(ns)
    links = [(robot, f"{prefix}r0", f"{prefix}xr", "10.213.1"),
             (gpu, f"{prefix}g0", f"{prefix}xg", "10.213.2")]  # fmt: skip
    for ns, dev, router_dev, subnet in links:
        _ip("link", "add", dev, "netns", ns, "type", "veth", "peer", "name", router_dev,
            "netns", router)  # fmt: skip
        _ip("-n", ns, "addr", "add", f"{subnet}.2/24", "dev", dev)
        _ip("-n", router, "addr", "add", f"{subnet}.1/24", "dev", router_dev)
        _ip("-n", ns, "link", "set", dev, "up")
        _ip("-n", router, "link", "set", router_dev, "up")
        _ip("-n", ns, "link", "set", "lo", "up")
        _ip("-n", ns, "route", "add", "default", "via", f"{subnet}.1")
    subprocess.run(
        ["ip", "netns", "exec", router, "sysctl", "-qw", "net.ipv4.ip_forward=1"],
        check=True, timeout=10,
    )  # fmt: skip
    return RoutedHosts(Host(robot, "10.213.1.2"), Host(gpu, "10.213.2.2"))


def _namespaces_available() -> str | None:
    """Why namespaces cannot be made here, or None when they can."""
    if sys.platform != "linux" or os.geteuid() != 0:
        return "needs root on Linux (network and mount namespaces)"
    for tool in ("ip", "unshare"):
        if shutil.which(tool) is None:
            return f"needs `{tool}`"
    probe = f"avla{os.getpid() % 100000}probe"
    try:
        _ip("netns", "add", probe)
    except subprocess.CalledProcessError as e:
        return f"cannot create a network namespace: {e.stderr.strip()}"
    _ip("netns", "del", probe)
    return None


@pytest.fixture
def routed_hosts() -> Iterator:
    """``routed_hosts(tag)`` builds one robot/router/GPU triple; all are deleted at teardown."""
    reason = _namespaces_available()
    if reason:
        pytest.skip(reason)
    made: list[str] = []

    def _make(tag: str) -> RoutedHosts:
        return _routed_hosts(tag, made)

    try:
        yield _make
    finally:
        for ns in made:
            subprocess.run(["ip", "netns", "del", ns], capture_output=True, timeout=10)
