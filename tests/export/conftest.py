"""Fixtures for the export tests: two recorded-format episodes exported once per session."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "data"))
from episode_bags import EpisodeBag  # noqa: E402

INSTRUCTIONS = ("pick up the red cup", "place it on the plate")
RED_STEP = 8  # camera frame i is red 8 * i (mod 256): far apart enough for a lossy codec


def coded_frame(camera: int, i: int, shape: tuple[int, int]) -> np.ndarray:
    frame = np.empty((*shape, 3), np.uint8)
    frame[...] = ((RED_STEP * i) % 256, 60 + 80 * camera, 128)
    return frame


@pytest.fixture(scope="session")
def bags(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("bags")
    for i, instruction in enumerate(INSTRUCTIONS):
        EpisodeBag(instruction=instruction, image_shape=(48, 64), frame=coded_frame).write(
            root / f"pick_20260101-12000{i}")
    return root


@pytest.fixture(scope="session")
def exported(bags: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("lerobot") / "dataset"
    result = subprocess.run([sys.executable, "-m", "audio_vla_core.cli.main", "export",
                             "lerobot", str(bags), str(out)], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "2 episodes, 98 frames at 25 fps, 2 task(s)" in result.stdout
    return out
