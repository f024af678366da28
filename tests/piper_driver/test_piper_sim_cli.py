"""piper-sim as a program: runs until SIGINT/SIGTERM, cleans up, refuses bad arguments."""
from __future__ import annotations

import signal
import subprocess
import sys
import time

import can
import pytest


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_runs_until_signalled_then_exits_cleanly(piper_sim, sig) -> None:
    sim = piper_sim()
    assert sim.proc.poll() is None
    sim.proc.send_signal(sig)
    assert sim.proc.wait(5.0) == 0
    assert not sim.path.exists() and not sim.path.is_symlink()
    out = sim.proc.output()
    assert "piper-sim: stopped; received 0 frames" in out and "Traceback" not in out


@pytest.mark.parametrize(("args", "message"), [
    (["--slcan", "{tmp}/file"], "exists and is not a symlink; refusing to replace"),
    (["--slcan", "{tmp}/p", "--initial", "0,0,0,0,0,0,0.5"],
     "initial gripper position 0.5 is outside [0.0, 0.07]"),
    (["--slcan", "{tmp}/p", "--low-speed-hz", "500"], "low_speed_hz must be in 0..200.0"),
])
def test_bad_arguments_are_one_line_and_exit_code_2(tmp_path, args, message) -> None:
    (tmp_path / "file").write_text("")
    cmd = [sys.executable, "-m", "piper_driver.sim", *(a.format(tmp=tmp_path) for a in args)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], lines


def test_scripted_leader_frames_reach_a_python_can_client(piper_sim) -> None:
    sim = piper_sim("--leader")
    bus = can.Bus(interface="slcan", channel=str(sim.path), sleep_after_open=0)
    # a teaching arm's control frames next to the follower's feedback
    expected = {0x155, 0x156, 0x157, 0x159, 0x2A1, 0x2A5, 0x2A6, 0x2A7, 0x2A8}
    seen: set[int] = set()
    try:
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and not expected <= seen:
            msg = bus.recv(0.2)
            if msg is not None:
                seen.add(msg.arbitration_id)
    finally:
        bus.shutdown()
    assert expected <= seen, sorted(map(hex, seen))
