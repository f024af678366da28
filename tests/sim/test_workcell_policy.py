"""The `workcell-policy` profile (what `make demo` runs): the shipped checkpoint erases the
MuJoCo whiteboard closed loop through the real driver, scored by tcr_node."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from support.rates import WHOLE_GRAPH_RERUN

REPO = Path(__file__).resolve().parents[2]
AUDIO_VLA = str(Path(sys.executable).with_name("audio-vla"))


@WHOLE_GRAPH_RERUN
def test_the_shipped_policy_erases_the_board_at_25_hz(tmp_path, ros_env):
    summary = tmp_path / "summary.json"
    run = subprocess.run(
        # The policy's start (torch, the checkpoint, a warm-up forward) took 17 s of a run
        # beside two busy processes: the duration leaves room for that and 30 s of execution.
        [AUDIO_VLA, "up", "workcell-policy", "--duration", "50", "--workspace",
         str(REPO / "ros2_ws"), "--set", f"run_summary.summary_path={summary}"],
        capture_output=True, text=True, timeout=150, env=ros_env,
    )
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-2000:]
    s = json.loads(summary.read_text())
    # On failure: every figure, and what the nodes warned about.
    why = json.dumps(s, indent=1) + "\n" + "\n".join(
        line for line in run.stdout.splitlines() if "WARN" in line or "ERROR" in line)[-4000:]
    assert s["executed_action_rate_hz"] is not None, why
    assert abs(s["executed_action_rate_hz"] - 25.0) < 0.5, why
    assert s["chunks"] > 60 and s["tcr"]["task"] == "EAWM", why
    # Ink erased by the policy's own motion: 0.03-0.90 of it in 35 to 50 s runs here, beyond the
    # scorer's error (under 0.5 % of the ink on synthetic boards).
    assert s["tcr"]["tcr"] > 0.01, why
    assert s["tcr"]["final"], why  # the score tcr_node published as it stopped, not a live one
    assert "TCR                      " in run.stdout and "ERROR" not in run.stdout
