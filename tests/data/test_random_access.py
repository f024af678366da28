"""Samples are read through the MCAP chunk index: one step touches a few chunks, not the bag."""

from __future__ import annotations

import pickle

import numpy as np
from episode_bags import EpisodeBag

SMALL_CHUNKS = 32 * 1024  # about 30 chunks for the 2 s episode


def test_one_sample_decodes_only_the_chunks_around_its_step(dataset_of):
    dataset = dataset_of(EpisodeBag(chunk_bytes=SMALL_CHUNKS))
    sample = dataset[30]
    bag = dataset.reader(0).bag
    assert bag.chunk_count >= 25
    assert bag.chunks_decoded <= 3
    assert bag.bytes_read < dataset.episodes[0].files[0].stat().st_size / 10
    assert sample.step == 30


def test_reading_every_step_in_order_decodes_each_chunk_about_once(dataset_of):
    dataset = dataset_of(EpisodeBag(chunk_bytes=SMALL_CHUNKS))
    for i in range(len(dataset)):
        dataset[i]
    bag = dataset.reader(0).bag
    assert bag.chunks_decoded <= bag.chunk_count


def test_random_order_gives_the_same_samples_as_in_order(dataset_of):
    dataset = dataset_of(EpisodeBag(chunk_bytes=SMALL_CHUNKS), EpisodeBag(chunk_bytes=SMALL_CHUNKS))
    order = np.random.default_rng(0).permutation(len(dataset))
    shuffled = {int(i): dataset[int(i)] for i in order}
    fresh = pickle.loads(pickle.dumps(dataset))  # as a DataLoader worker receives it
    for i in (0, 48, 49, 97):
        a, b = shuffled[i], fresh[i]
        assert (a.episode_id, a.step) == (b.episode_id, b.step)
        np.testing.assert_array_equal(a.images["wrist"], b.images["wrist"])
        np.testing.assert_array_equal(a.audio, b.audio)
    assert shuffled[49].step == 0 and shuffled[49].episode_id != shuffled[48].episode_id


def test_a_split_bag_gives_the_samples_of_the_same_bag_in_one_file(dataset_of, tmp_path, spec):
    from audio_vla_core.data.index_cache import cached_index

    whole, split = dataset_of(EpisodeBag(chunk_bytes=SMALL_CHUNKS)), dataset_of(
        EpisodeBag(chunk_bytes=SMALL_CHUNKS, split_s=0.5))
    assert len(split.episodes[0].files) >= 4 and len(whole.episodes[0].files) == 1
    assert len(split) == len(whole)
    fresh = pickle.loads(pickle.dumps(split))
    for i in np.random.default_rng(1).permutation(len(whole))[:20]:
        a, b = whole[int(i)], fresh[int(i)]
        for camera in a.images:
            np.testing.assert_array_equal(a.images[camera], b.images[camera])
        np.testing.assert_array_equal(a.audio, b.audio)
        np.testing.assert_array_equal(a.actions, b.actions)
        np.testing.assert_array_equal(a.proprio, b.proprio)
    folder = split.episodes[0].folder
    cached = cached_index(folder, spec, tmp_path / "cache")
    again = cached_index(folder, spec, tmp_path / "cache")  # read back from the entry
    assert again.files == cached.files == split.episodes[0].files
    np.testing.assert_array_equal(again.cameras["wrist"].locators,
                                  split.episodes[0].cameras["wrist"].locators)
