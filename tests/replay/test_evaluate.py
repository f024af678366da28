"""`audio-vla replay BAG --evaluate CHECKPOINT`: per-joint L1 against the recorded leader,
deterministic, with a plot; and the metric itself on arrays with a known answer."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from audio_vla_core.replay.evaluate import Evaluation
from support.checkpoints import tiny_checkpoint

REPO = Path(__file__).resolve().parents[2]
SAMPLE = next((REPO / "bags" / "samples").glob("*/metadata.yaml")).parent
AUDIO_VLA = str(Path(sys.executable).with_name("audio-vla"))


def evaluation(predicted: np.ndarray, recorded: np.ndarray, mask: np.ndarray) -> Evaluation:
    proprio = np.full((len(predicted), 7), 0.5, np.float32)
    return Evaluation(Path("ep"), np.arange(len(predicted)) * 0.04, predicted, recorded, mask,
                      proprio, step_s=0.04, wall_s=0.5)


def test_l1_counts_only_the_rows_inside_the_episode() -> None:
    recorded = np.zeros((3, 2, 7), np.float32)
    predicted = np.ones((3, 2, 7), np.float32) * np.arange(1, 8, dtype=np.float32) / 10
    predicted[2, 1] = 100.0  # past the end: masked out
    mask = np.array([[True, True], [True, True], [True, False]])
    e = evaluation(predicted, recorded, mask)
    np.testing.assert_allclose(e.per_joint_l1(), np.arange(1, 8) / 10, rtol=1e-6)
    np.testing.assert_allclose(e.first_action_l1(), np.arange(1, 8) / 10, rtol=1e-6)
    np.testing.assert_allclose(e.hold_l1(), np.full(7, 0.5), rtol=1e-6)
    assert e.as_dict()["l1_arm_mean_rad"] == pytest.approx(0.35)
    assert e.realtime_factor == pytest.approx(3 * 0.04 / 0.5)


def run_evaluate(checkpoint: Path, out: Path) -> subprocess.CompletedProcess:
    return subprocess.run([AUDIO_VLA, "replay", str(SAMPLE), "--evaluate", str(checkpoint),
                           "--out", str(out)], capture_output=True, text=True, timeout=170)


def test_evaluate_is_identical_across_runs_and_writes_a_plot(tmp_path: Path) -> None:
    checkpoint = tiny_checkpoint(tmp_path / "ck")
    first, second = run_evaluate(checkpoint, tmp_path / "a"), run_evaluate(checkpoint,
                                                                           tmp_path / "b")
    assert first.returncode == 0, first.stderr
    assert second.returncode == 0, second.stderr
    a = json.loads((tmp_path / "a" / "evaluation.json").read_text())
    b = json.loads((tmp_path / "b" / "evaluation.json").read_text())
    assert a == b
    steps = a["steps"]
    assert 150 < steps < 260 and a["chunk_size"] == 25  # 25 Hz steps of a ~8 s episode
    assert set(a["l1_per_joint"]) == {"joint1", "joint2", "joint3", "joint4", "joint5",
                                      "joint6", "gripper"}
    assert all(v > 0 for v in a["l1_per_joint"].values())
    png = (tmp_path / "a" / "trajectories.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000
    assert "joint1" in first.stdout and f"{steps} steps" in first.stdout


def test_shipped_checkpoint_follows_the_sample_better_than_holding_still(tmp_path) -> None:
    out = tmp_path / "eval"
    result = run_evaluate(REPO / "checkpoints" / "sim-tiny", out)
    assert result.returncode == 0, result.stderr
    result = json.loads((out / "evaluation.json").read_text())
    arm = [f"joint{i}" for i in range(1, 7)]
    trained = sum(result["l1_per_joint"][j] for j in arm)
    hold = sum(result["hold_l1_per_joint"][j] for j in arm)
    assert trained < 0.5 * hold, (trained, hold)


def test_a_missing_checkpoint_is_one_line(tmp_path: Path) -> None:
    result = run_evaluate(tmp_path / "nothing", tmp_path / "out")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert str(tmp_path / "nothing") in result.stderr
