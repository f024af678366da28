"""Fixtures for the dataset tests: synthetic episode bags with known stamps and contents."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

# The helper beside this file (tests/training and tests/export import it the same way).
sys.path.insert(0, str(Path(__file__).parent))
from episode_bags import EpisodeBag  # noqa: E402

from audio_vla_core.data.dataset import EpisodeDataset  # noqa: E402
from audio_vla_core.data.index import build_index  # noqa: E402
from audio_vla_core.data.spec import DatasetSpec  # noqa: E402


@pytest.fixture
def spec() -> DatasetSpec:
    return DatasetSpec()


@pytest.fixture
def dataset_of(tmp_path: Path, spec: DatasetSpec):
    """``dataset_of(EpisodeBag(...), ...)``: the bags written, indexed and wrapped."""
    written = 0

    def _make(*bags: EpisodeBag, **options) -> EpisodeDataset:
        nonlocal written
        episodes = []
        for bag in bags:
            written += 1
            episodes.append(build_index(bag.write(tmp_path / f"ep{written}"), spec))
        return EpisodeDataset(episodes, spec, **options)

    return _make
