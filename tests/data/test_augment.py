"""Image augmentation: off leaves frames exactly as resized; on changes them reproducibly."""

from __future__ import annotations

import numpy as np
import pytest
from episode_bags import EpisodeBag

from audio_vla_core.data.augment import ImageAugment
from audio_vla_core.errors import ConfigError


def textured(camera: int, i: int, shape: tuple[int, int]) -> np.ndarray:
    y, x = np.mgrid[: shape[0], : shape[1]]
    return np.stack([(x * 7 + i) % 256, (y * 5 + 40 * camera) % 256, (x + y) % 256],
                    axis=-1).astype(np.uint8)


@pytest.fixture
def bag() -> EpisodeBag:
    return EpisodeBag(frame=textured, image_shape=(48, 64))


def test_off_gives_the_plain_resize(dataset_of):
    sample = dataset_of(EpisodeBag())[10]
    for image in sample.images.values():
        assert image.shape == (224, 224, 3) and image.dtype == np.uint8
        assert (image == image[0, 0]).all()  # a uniform frame stays uniform


def test_on_changes_frames_reproducibly(dataset_of, bag):
    plain = dataset_of(bag)
    augmented = dataset_of(bag, augment=ImageAugment(), seed=3)
    again = dataset_of(bag, augment=ImageAugment(), seed=3)
    other_seed = dataset_of(bag, augment=ImageAugment(), seed=4)
    for step in (0, 25):
        a = augmented[step].images["wrist"]
        assert a.shape == (224, 224, 3) and a.dtype == np.uint8
        assert not np.array_equal(a, plain[step].images["wrist"])
        np.testing.assert_array_equal(a, again[step].images["wrist"])
        assert not np.array_equal(a, other_seed[step].images["wrist"])
    before = augmented[5].images["third_person"]
    augmented.set_epoch(1)
    assert not np.array_equal(before, augmented[5].images["third_person"])
    # only the images are augmented
    np.testing.assert_array_equal(augmented[5].audio, plain[5].audio)
    np.testing.assert_array_equal(augmented[5].actions, plain[5].actions)


def test_zero_ranges_are_the_identity():
    image = textured(0, 3, (32, 32))
    identity = ImageAugment(min_crop_area=1.0, brightness=0, contrast=0, saturation=0)
    np.testing.assert_array_equal(identity(image, np.random.default_rng(0)), image)


@pytest.mark.parametrize("options", [{"min_crop_area": 0.0}, {"brightness": 1.5},
                                     {"saturation": -0.1}])
def test_bad_ranges_are_refused(options):
    with pytest.raises(ConfigError):
        ImageAugment(**options)
