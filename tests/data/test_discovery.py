"""Bag folders from patterns: folders, globs, mcap files and folders of bags."""

from __future__ import annotations

import pytest
from episode_bags import EpisodeBag

from audio_vla_core.data.discovery import find_bags
from audio_vla_core.errors import ConfigError


@pytest.fixture
def root(tmp_path):
    for name in ("pick/2026-01-01/pick_a", "pick/2026-01-02/pick_b", "pour/2026-01-01/pour_a"):
        EpisodeBag().write(tmp_path / name)
    return tmp_path


def names(paths) -> list[str]:
    return [p.name for p in paths]


def test_a_folder_of_bags_means_every_bag_below_it(root):
    assert names(find_bags([str(root)])) == ["pick_a", "pick_b", "pour_a"]


def test_globs_and_mcap_files(root):
    assert names(find_bags([f"{root}/pick/**/pick_*"])) == ["pick_a", "pick_b"]
    mcap = next((root / "pour/2026-01-01/pour_a").glob("*.mcap"))
    assert names(find_bags([str(mcap), f"{root}/pour"])) == ["pour_a"]


def test_a_pattern_matching_no_bag_is_an_error(root):
    with pytest.raises(ConfigError, match="no bags match 'nowhere/\\*\\*'"):
        find_bags([f"{root}/pick", "nowhere/**"])
