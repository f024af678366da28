"""Live inputs prepared as the dataset prepares training samples: images area-resized to the
dataset's square before the model's own resize, so what the policy sees live matches what it
was trained on. Frames are resized as they arrive, off the 25 Hz tick."""

from __future__ import annotations

import numpy as np

from audio_vla_core.data.image import resize_square
from audio_vla_core.data.spec import DatasetSpec
from audio_vla_core.model.config import ModelConfig
from audio_vla_core.model.observation import Observation
from audio_vla_core.policy.assembly import Assembled


def training_image_size(config: ModelConfig) -> int | None:
    return DatasetSpec.for_model(config).image_size


def arrived_image(image: np.ndarray, image_size: int | None) -> np.ndarray:
    return image if image_size is None else resize_square(image, image_size)


def model_observation(obs: Assembled, instruction: str, image_size: int | None) -> Observation:
    """Images that did not come through :func:`arrived_image` are resized here."""
    images = {camera: arrived_image(image, image_size) for camera, image in obs.images.items()}
    return Observation(images, obs.audio, obs.proprio, instruction)
