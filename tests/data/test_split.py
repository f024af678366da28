"""The train/validation split is by episode, stable, and independent of the listing order."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from audio_vla_core.data.split import episode_hash, split_episodes
from audio_vla_core.errors import ConfigError


def episodes(n: int) -> list:
    return [SimpleNamespace(episode_id=f"pick_20260101-{i:06d}") for i in range(n)]


def ids(items) -> set[str]:
    return {e.episode_id for e in items}


def test_same_episodes_same_split_in_any_order():
    eps = episodes(50)
    train, val = split_episodes(eps, 0.2)
    train2, val2 = split_episodes(list(reversed(eps)), 0.2)
    assert ids(val) == ids(val2) and ids(train) == ids(train2)
    assert ids(val) == {e.episode_id for e in eps if episode_hash(e.episode_id) < 0.2}
    assert not ids(train) & ids(val) and len(train) + len(val) == 50


def test_adding_recordings_moves_no_existing_episode():
    train, val = split_episodes(episodes(50), 0.2)
    train_more, val_more = split_episodes(episodes(200), 0.2)
    assert ids(val) <= ids(val_more) and ids(train) <= ids(train_more)


def test_the_fraction_is_met_on_average():
    _, val = split_episodes(episodes(2000), 0.1)
    assert 150 <= len(val) <= 250


@pytest.mark.parametrize(("n", "fraction", "val_count"),
                         [(1, 0.5, 0), (2, 0.01, 1), (2, 0.99, 1), (5, 0.0, 0)])
def test_small_sets_keep_one_episode_on_each_side(n, fraction, val_count):
    train, val = split_episodes(episodes(n), fraction)
    assert len(val) == val_count and len(train) == n - val_count


def test_duplicate_episode_ids_are_refused():
    with pytest.raises(ConfigError, match="share an episode id"):
        split_episodes(episodes(3) + episodes(1), 0.3)


def test_fraction_out_of_range_is_refused():
    with pytest.raises(ConfigError, match="val_fraction"):
        split_episodes(episodes(3), 1.0)
