"""A bag is scanned once: its index comes back from the cache until the bag changes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import yaml
from episode_bags import EpisodeBag

from audio_vla_core.data import index_cache
from audio_vla_core.data.index import build_index
from audio_vla_core.data.index_cache import cached_index


def assert_same(a, b) -> None:
    for field in dataclasses.fields(a):
        x, y = getattr(a, field.name), getattr(b, field.name)
        if isinstance(x, dict):
            assert x.keys() == y.keys()
            for key in x:
                if isinstance(x[key], np.ndarray):
                    np.testing.assert_array_equal(x[key], y[key])
                else:
                    assert_same(x[key], y[key])
        elif dataclasses.is_dataclass(x):
            assert_same(x, y)
        elif isinstance(x, np.ndarray):
            np.testing.assert_array_equal(x, y)
            assert x.dtype == y.dtype
        else:
            assert x == y, field.name


@pytest.fixture
def no_scan(monkeypatch):
    def refuse(*args):
        raise AssertionError("the bag was scanned again")

    monkeypatch.setattr(index_cache, "build_index", refuse)


def test_the_cached_index_equals_a_fresh_scan(tmp_path, spec, request):
    folder = EpisodeBag().write(tmp_path / "ep")
    first = cached_index(folder, spec, tmp_path / "cache")
    assert len(list((tmp_path / "cache").glob("*.npz"))) == 1
    request.getfixturevalue("no_scan")
    assert_same(cached_index(folder, spec, tmp_path / "cache"), first)
    assert_same(first, build_index(folder, spec))


def test_editing_the_bag_metadata_makes_a_new_entry(tmp_path, spec):
    folder = EpisodeBag().write(tmp_path / "ep")
    cached_index(folder, spec, tmp_path / "cache")
    meta_file = folder / "metadata.yaml"
    meta = yaml.safe_load(meta_file.read_text())
    meta["rosbag2_bagfile_information"]["custom_data"]["audio_vla.instruction"] = "wipe it"
    meta_file.write_text(yaml.safe_dump(meta))
    assert cached_index(folder, spec, tmp_path / "cache").instruction == "wipe it"
    assert len(list((tmp_path / "cache").glob("*.npz"))) == 2


def test_another_spec_is_another_entry(tmp_path, spec):
    folder = EpisodeBag().write(tmp_path / "ep")
    cached_index(folder, spec, tmp_path / "cache")
    other = dataclasses.replace(spec, fps=20)
    assert cached_index(folder, other, tmp_path / "cache").step_ns == 50_000_000
