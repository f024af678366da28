"""`audio-vla doctor`: a table of checks, exit code from what the chosen profile requires."""

from __future__ import annotations

import glob
import sys
import textwrap
from pathlib import Path

from audio_vla_core.doctor import check_disk, run_checks

AUDIO_VLA = str(Path(sys.executable).parent / "audio-vla")
REPO = Path(__file__).resolve().parents[2]


def has_socketcan() -> bool:
    return any(Path(p, "type").read_text().strip() == "280" for p in glob.glob("/sys/class/net/*"))


def test_every_check_reports(tmp_path):
    results = {r.name: r for r in run_checks(tmp_path)}
    assert list(results) == [
        "rclpy",
        "interfaces",
        "DDS profile",
        "CAN",
        "audio",
        "cameras",
        "GPU",
        "disk",
    ]
    assert results["rclpy"].ok and "rmw_fastrtps_cpp" in results["rclpy"].detail
    assert results["interfaces"].ok
    assert results["DDS profile"].ok and "SHM segment 16 MB" in results["DDS profile"].detail
    assert results["CAN"].ok == has_socketcan()
    assert results["cameras"].ok == bool(glob.glob("/dev/video*"))


def test_disk_threshold(tmp_path):
    result = check_disk(tmp_path / "bags")
    assert str(tmp_path / "bags") in result.detail and "GB free" in result.detail


def test_exit_code_follows_the_profile(spawn, tmp_path):
    ws = tmp_path / "ros2_ws"
    (ws / "launch").mkdir(parents=True)
    (ws / "launch" / "needs_can.yaml").write_text(
        textwrap.dedent("""\
        requires: [can]
        nodes:
          - {name: a, package: p, executable: e}
        """)
    )
    env_ws = {"AUDIO_VLA_WORKSPACE": str(ws)}
    plain = spawn([AUDIO_VLA, "doctor"], name="doctor-plain")
    assert plain.wait(timeout=60) == 0
    assert "everything this profile needs is here" in plain.output()
    import os

    proc = spawn(
        [AUDIO_VLA, "doctor", "--profile", "needs_can"],
        name="doctor-can",
        env={**os.environ, **env_ws},
    )
    code = proc.wait(timeout=60)
    out = proc.output()
    if has_socketcan():
        assert code == 0
    else:
        assert code == 1
        assert "missing for this profile: CAN" in out
    assert "Traceback" not in out
