"""Dataset statistics: the min/max bounds the model normalises with, from the step tables."""

from __future__ import annotations

import numpy as np
import pytest
from episode_bags import JOINT_NS, MS, EpisodeBag, Stream, joint_positions

from audio_vla_core.data.errors import DatasetError
from audio_vla_core.data.stats import DatasetStats, FeatureStats


def test_bounds_are_those_of_the_steps_of_every_episode(dataset_of):
    # Episode 1 as usual; episode 2's leader starts later, so its steps hold later states.
    dataset = dataset_of(EpisodeBag(), EpisodeBag(leader=Stream(203 * MS, JOINT_NS, 300, MS)))
    stats = DatasetStats.of(dataset.episodes)
    # Episode 1: follower states 7..391 and leader states 7..391 at its steps (40..1960 ms).
    # Episode 2's steps run from 203 ms (leader state 0) to 1683 ms (its leader stops at
    # 1698 ms): 38 steps, leader states 0..296.
    np.testing.assert_allclose(stats.proprio.min, joint_positions(0, 7), rtol=1e-6)
    np.testing.assert_allclose(stats.proprio.max, joint_positions(0, 391), rtol=1e-6)
    np.testing.assert_allclose(stats.actions.min, joint_positions(1, 0), rtol=1e-6)
    np.testing.assert_allclose(stats.actions.max, joint_positions(1, 391), rtol=1e-6)
    assert stats.actions.count == sum(e.steps for e in dataset.episodes) == 49 + 38
    norm = stats.norm_stats()
    assert norm.action_min.dtype == np.float32
    np.testing.assert_array_equal(norm.action_max, joint_positions(1, 391).astype(np.float32))
    np.testing.assert_array_equal(norm.proprio_min, joint_positions(0, 7).astype(np.float32))


def test_padding_adds_no_values():
    rows = np.array([[0.0, 1.0], [2.0, 3.0], [4.0, 8.0]], np.float32)
    stats = FeatureStats.of(rows)
    np.testing.assert_array_equal(stats.mean, [2.0, 4.0])
    np.testing.assert_allclose(stats.std, [np.sqrt(8 / 3), np.sqrt(26 / 3)])
    np.testing.assert_array_equal(stats.quantiles["q50"], [2.0, 3.0])
    assert stats.count == 3


def test_no_episodes_is_an_error():
    with pytest.raises(DatasetError, match="no episodes"):
        DatasetStats.of([])
