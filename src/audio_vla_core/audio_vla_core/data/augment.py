"""Training-time image augmentation: a random crop and colour jitter per camera frame.

The recipe follows OpenVLA's: a crop of 90-100 % of the area resized back, and brightness,
contrast and saturation jitter of +-20 %. Each draw comes from a generator seeded by the
sample and the epoch, so a run (and a resumed run) sees the same augmented frames.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from audio_vla_core.errors import ConfigError

LUMA = np.array([0.299, 0.587, 0.114], dtype=np.float32)


@dataclass(frozen=True)
class ImageAugment:
    """Ranges of the random transforms; a factor of 0 switches that transform off."""

    min_crop_area: float = 0.9
    brightness: float = 0.2
    contrast: float = 0.2
    saturation: float = 0.2

    def __post_init__(self) -> None:
        if not 0.0 < self.min_crop_area <= 1.0:
            raise ConfigError(f"min_crop_area must be in (0, 1], got {self.min_crop_area}")
        for key in ("brightness", "contrast", "saturation"):
            if not 0.0 <= getattr(self, key) < 1.0:
                raise ConfigError(f"augmentation {key} must be in [0, 1), got {getattr(self, key)}")

    def __call__(self, image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """A transformed copy of a uint8 ``H x W x 3`` image, same shape."""
        out = self._crop(image, rng).astype(np.float32)
        out *= rng.uniform(1 - self.brightness, 1 + self.brightness)
        gray = out @ LUMA
        out = (out - gray.mean()) * rng.uniform(1 - self.contrast, 1 + self.contrast) + gray.mean()
        gray = (out @ LUMA)[..., None]
        out = (out - gray) * rng.uniform(1 - self.saturation, 1 + self.saturation) + gray
        return np.clip(out + 0.5, 0, 255).astype(np.uint8)

    def _crop(self, image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        height, width = image.shape[:2]
        side = np.sqrt(rng.uniform(self.min_crop_area, 1.0))
        h, w = max(1, round(height * side)), max(1, round(width * side))
        top = int(rng.integers(0, height - h + 1))
        left = int(rng.integers(0, width - w + 1))
        crop = image[top : top + h, left : left + w]
        return cv2.resize(crop, (width, height), interpolation=cv2.INTER_LINEAR)
