"""The `sim` profile (piper-sim's kinematic arm, no MuJoCo): the shipped checkpoint drives the
simulated arm through the real driver, and the run ends with its summary."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from support.rates import WHOLE_GRAPH_RERUN

REPO = Path(__file__).resolve().parents[2]
AUDIO_VLA = str(Path(sys.executable).with_name("audio-vla"))


@WHOLE_GRAPH_RERUN
def test_sim_profile_executes_chunks_at_25_hz_and_summarises_the_run(tmp_path, ros_env):
    summary = tmp_path / "summary.json"
    run = subprocess.run(
        # The policy's start (torch, the checkpoint, a warm-up forward) took 17 s of a run
        # beside two busy processes: the duration leaves room for that and 20 s of execution.
        [AUDIO_VLA, "up", "sim", "--duration", "40", "--workspace", str(REPO / "ros2_ws"),
         "--set", f"run_summary.summary_path={summary}"],
        capture_output=True, text=True, timeout=120, env=ros_env,
    )
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-2000:]
    s = json.loads(summary.read_text())
    assert s["chunks"] > 40  # a new chunk five times a second once warmed up
    assert s["executed_action_rate_hz"] is not None, json.dumps(s, indent=1)
    assert abs(s["executed_action_rate_hz"] - 25.0) < 0.5, json.dumps(s, indent=1)
    assert s["executed_actions"] > 200
    assert s["refusals"] < 0.1 * s["chunks"], s  # stale inputs happen on a loaded machine
    assert s["inference_p50_ms"] is not None and s["observation_age_max_ms"] < 100
    assert "executed action rate" in run.stdout
    assert "TCR                      no scorer in this run" in run.stdout
    assert "ERROR" not in run.stdout, "a clean run logs no error (the device stops last)"
