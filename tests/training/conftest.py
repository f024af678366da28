"""Fixtures for the training tests: recorded-format episode bags and the CLI as a process."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "data"))
from episode_bags import EpisodeBag  # noqa: E402

INSTRUCTIONS = ("pick up the red cup", "place it on the plate", "pick up the blue cup",
                "wipe the table")


def run_cli(*args: str, timeout: float = 240,
            launcher: tuple[str, ...] = (sys.executable, "-m")) -> subprocess.CompletedProcess:
    """``python -m audio_vla_core.cli.main ARGS`` (or another launcher, e.g. torchrun)."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "TOKENIZERS_PARALLELISM": "false"}
    return subprocess.run([*launcher, "audio_vla_core.cli.main", *args], capture_output=True,
                          text=True, timeout=timeout, env=env)


@pytest.fixture(scope="session")
def cli():
    """The CLI as a subprocess: ``cli(*args, launcher=...)``."""
    return run_cli


@pytest.fixture(scope="session")
def bags(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Four 2 s episodes (49 steps each) under one folder, as the recorder lays them out."""
    root = tmp_path_factory.mktemp("bags")
    for i, instruction in enumerate(INSTRUCTIONS):
        EpisodeBag(instruction=instruction, task="pick").write(
            root / "pick" / "2026-01-01" / f"pick_20260101-10000{i}")
    return root
