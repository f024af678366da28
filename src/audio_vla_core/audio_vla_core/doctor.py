"""What works on this machine: each check returns a result without raising, so one broken
piece never hides the others."""

from __future__ import annotations

import glob
import importlib
import os
import shutil
import subprocess
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from audio_vla_core.dds import DEFAULT_PROFILE, PROFILE_ENV

MIN_FREE_GB = 2.0
ARPHRD_CAN = "280"  # /sys/class/net/<if>/type of a SocketCAN interface


@dataclass(frozen=True)
class CheckResult:
    name: str
    ok: bool
    detail: str
    # The profile requirement this check stands for; None = needed by every profile.
    requirement: str | None = None


def check_rclpy() -> CheckResult:
    try:
        import rclpy  # noqa: F401
        from rclpy.utilities import get_rmw_implementation_identifier
    except ImportError as e:
        return CheckResult("rclpy", False, f"cannot import rclpy: {e}; run `make setup`")
    return CheckResult("rclpy", True, f"rmw {get_rmw_implementation_identifier()}")


def check_interfaces() -> CheckResult:
    modules = [
        "audio_vla_msgs.msg",
        "audio_vla_msgs.srv",
        "sensor_msgs.msg",
        "trajectory_msgs.msg",
        "diagnostic_msgs.msg",
        "std_srvs.srv",
    ]
    missing = []
    for module in modules:
        try:
            importlib.import_module(module)
        except ImportError:
            missing.append(module)
    if missing:
        return CheckResult(
            "interfaces", False, f"cannot import {', '.join(missing)}; run `make setup`"
        )
    return CheckResult(
        "interfaces", True, "audio_vla_msgs, sensor/trajectory/diagnostic msgs, std_srvs"
    )


def check_dds_profile() -> CheckResult:
    path = Path(os.environ.get(PROFILE_ENV, DEFAULT_PROFILE))
    source = f"from ${PROFILE_ENV}" if PROFILE_ENV in os.environ else "packaged"
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as e:
        return CheckResult("DDS profile", False, f"{path} ({source}) unreadable: {e}")
    sizes = [int(el.text) for el in root.iter() if el.tag.endswith("segment_size") and el.text]
    shm = f", SHM segment {max(sizes) // 2**20} MB" if sizes else ", default SHM segment"
    return CheckResult("DDS profile", True, f"{path.name} ({source}){shm}")


def check_can() -> CheckResult:
    interfaces = []
    for dev in sorted(glob.glob("/sys/class/net/*")):
        try:
            if Path(dev, "type").read_text().strip() == ARPHRD_CAN:
                state = Path(dev, "operstate").read_text().strip()
                interfaces.append(f"{Path(dev).name} ({state})")
        except OSError:
            continue
    try:
        import can  # noqa: F401
    except ImportError:
        return CheckResult("CAN", False, "python-can not installed; run `make setup`", "can")
    if not interfaces:
        return CheckResult(
            "CAN", False, "no SocketCAN interface (python-can virtual/slcan still usable)", "can"
        )
    up = any(i.endswith("(up)") or i.endswith("(unknown)") for i in interfaces)
    detail = ", ".join(interfaces) + (
        "" if up else "; bring one up: ip link set can0 up type can bitrate 1000000"
    )
    return CheckResult("CAN", up, detail, "can")


def check_audio() -> CheckResult:
    try:
        import sounddevice as sd
    except (ImportError, OSError) as e:
        return CheckResult(
            "audio", False, f"PortAudio unavailable ({e}); install libportaudio2", "audio"
        )
    apis = [api["name"] for api in sd.query_hostapis()]
    inputs = [
        f"{d['name']} ({d['max_input_channels']} in, {d['default_samplerate']:g} Hz)"
        for d in sd.query_devices()
        if d["max_input_channels"] >= 2
    ]
    hint = (
        "" if any("JACK" in a for a in apis) else "; JACK not seen (start jackd before PortAudio)"
    )
    if not inputs:
        return CheckResult(
            "audio",
            False,
            f"no 2-channel input device; host APIs: {', '.join(apis)}{hint}",
            "audio",
        )
    return CheckResult(
        "audio", True, f"{'; '.join(inputs[:3])}; host APIs: {', '.join(apis)}", "audio"
    )


def check_cameras() -> CheckResult:
    devices = sorted(glob.glob("/dev/video*"))
    try:
        import cv2

        opencv = f"OpenCV {cv2.__version__}"
    except ImportError:
        return CheckResult("cameras", False, "OpenCV not installed; run `make setup`", "camera")
    if not devices:
        return CheckResult(
            "cameras",
            False,
            f"no /dev/video* device ({opencv}; files and folders still work)",
            "camera",
        )
    return CheckResult("cameras", True, f"{', '.join(devices)} ({opencv})", "camera")


def check_gpu() -> CheckResult:
    try:
        import torch
    except ImportError:
        torch = None
    if torch is not None and torch.cuda.is_available():
        names = [torch.cuda.get_device_name(i) for i in range(torch.cuda.device_count())]
        return CheckResult("GPU", True, f"{', '.join(names)} (torch {torch.__version__})", "gpu")
    if shutil.which("nvidia-smi"):
        try:
            out = subprocess.run(
                ["nvidia-smi", "-L"], capture_output=True, text=True, timeout=10
            ).stdout
        except (OSError, subprocess.TimeoutExpired):
            out = ""
        if out.strip():
            build = f"torch {torch.__version__} has no CUDA" if torch else "torch not installed"
            return CheckResult("GPU", False, f"{out.strip().splitlines()[0]}, but {build}", "gpu")
    detail = "none (CPU inference only)" if torch else "none; torch not installed"
    return CheckResult("GPU", False, detail, "gpu")


def check_disk(bags: Path) -> CheckResult:
    folder = bags if bags.exists() else bags.parent
    free_gb = shutil.disk_usage(folder).free / 1e9
    return CheckResult(
        "disk",
        free_gb >= MIN_FREE_GB,
        f"{free_gb:.1f} GB free in {bags}"
        + ("" if free_gb >= MIN_FREE_GB else f" (< {MIN_FREE_GB:g} GB)"),
    )


def run_checks(bags: Path) -> list[CheckResult]:
    checks: list[Callable[[], CheckResult]] = [
        check_rclpy,
        check_interfaces,
        check_dds_profile,
        check_can,
        check_audio,
        check_cameras,
        check_gpu,
        lambda: check_disk(bags),
    ]
    return [check() for check in checks]


def is_required(result: CheckResult, requires: tuple[str, ...]) -> bool:
    return result.requirement is None or result.requirement in requires
