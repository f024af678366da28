"""Statistics of the action and proprio tables of a set of episodes (no bag reads).

Every step counts once: the action rows are the leader positions at the steps (chunk padding
adds no values), the proprio rows the follower positions. The model normalises with the
min/max bounds; the export writes all of them to LeRobot's stats.json.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from audio_vla_core.data.errors import DatasetError
from audio_vla_core.data.index import EpisodeIndex

if TYPE_CHECKING:
    from audio_vla_core.model.normalization import NormStats

QUANTILES = {"q01": 0.01, "q10": 0.10, "q50": 0.50, "q90": 0.90, "q99": 0.99}


@dataclass(frozen=True)
class FeatureStats:
    """Per-dimension statistics of one feature over ``count`` rows."""

    min: np.ndarray
    max: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    count: int
    quantiles: dict[str, np.ndarray]

    @classmethod
    def of(cls, rows: np.ndarray) -> FeatureStats:
        """Statistics of ``rows [N, ...]`` over the first axis (computed in float64)."""
        if len(rows) == 0:
            raise DatasetError("statistics of an empty set of steps")
        x = np.asarray(rows, dtype=np.float64)
        return cls(x.min(0), x.max(0), x.mean(0), x.std(0), len(x),
                   {k: np.quantile(x, q, axis=0) for k, q in QUANTILES.items()})


@dataclass(frozen=True)
class DatasetStats:
    actions: FeatureStats
    proprio: FeatureStats

    @classmethod
    def of(cls, episodes: Sequence[EpisodeIndex]) -> DatasetStats:
        if not episodes:
            raise DatasetError("no episodes to compute statistics from")
        return cls(FeatureStats.of(np.concatenate([e.actions for e in episodes])),
                   FeatureStats.of(np.concatenate([e.proprio for e in episodes])))

    def norm_stats(self) -> NormStats:
        """The min/max bounds the model's normaliser takes."""
        from audio_vla_core.model.normalization import NormStats

        return NormStats(action_min=self.actions.min.astype(np.float32),
                         action_max=self.actions.max.astype(np.float32),
                         proprio_min=self.proprio.min.astype(np.float32),
                         proprio_max=self.proprio.max.astype(np.float32))
