"""Per-channel running statistics of image and audio streams (too large to keep whole)."""

from __future__ import annotations

import numpy as np


class ChannelMoments:
    """min, max, mean and std per channel over every value added; ``count`` is the number of
    items (images, audio windows) added, as LeRobot counts them. ``shape`` is how the
    stats.json entry broadcasts against the feature (e.g. (3, 1, 1) for images)."""

    def __init__(self, channels: int, shape: tuple[int, ...]) -> None:
        self.shape = shape
        self.count = 0
        self._values = 0
        self._sum = np.zeros(channels)
        self._squares = np.zeros(channels)
        self._min = np.full(channels, np.inf)
        self._max = np.full(channels, -np.inf)

    def add(self, values: np.ndarray) -> None:
        """One item's ``values [N, channels]``, already in the units stats.json reports."""
        x = np.asarray(values, dtype=np.float64)
        self.count += 1
        self._values += len(x)
        self._sum += x.sum(0)
        self._squares += (x * x).sum(0)
        self._min = np.minimum(self._min, x.min(0))
        self._max = np.maximum(self._max, x.max(0))

    def stats(self) -> dict[str, list]:
        values = max(self._values, 1)
        mean = self._sum / values
        std = np.sqrt(np.maximum(self._squares / values - mean * mean, 0.0))
        return {"min": self._min.reshape(self.shape).tolist(),
                "max": self._max.reshape(self.shape).tolist(),
                "mean": mean.reshape(self.shape).tolist(),
                "std": std.reshape(self.shape).tolist(),
                "count": [self.count]}
