"""Deterministic test signals: an image whose content follows from a burned-in frame counter,
and a per-channel sine whose samples follow from the frame index. A receiver can recompute
exactly what it should have got, so transport tests compare content, not just counts."""

from __future__ import annotations

import functools

import numpy as np

COUNTER_PIXELS = 4  # the counter is stored big-endian in the red channel of the first pixels


@functools.cache
def _bars(height: int, width: int) -> np.ndarray:
    cols = np.arange(width)
    bars = (cols * 8 // width).astype(np.uint8)
    image = np.empty((height, width, 3), dtype=np.uint8)
    image[..., 0] = np.where(bars & 1, 255, 32)
    image[..., 1] = np.where(bars & 2, 255, 32)
    image[..., 2] = np.where(bars & 4, 255, 32)
    image.flags.writeable = False
    return image


def pattern_image(index: int, height: int = 480, width: int = 640) -> np.ndarray:
    """RGB uint8 colour bars with a bar moving one column per frame and the counter burned in."""
    image = _bars(height, width).copy()
    image[:, index % width] = 255 - image[:, index % width]
    rows = ((np.arange(height) + index % 256) % 256).astype(np.uint8)
    image[..., 1] ^= rows[:, None]
    image[0, :COUNTER_PIXELS, 0] = np.frombuffer(
        int(index).to_bytes(COUNTER_PIXELS, "big"), np.uint8
    )
    return image


def read_counter(image: np.ndarray) -> int:
    """The frame index burned into ``image`` by :func:`pattern_image`."""
    return int.from_bytes(bytes(image[0, :COUNTER_PIXELS, 0]), "big")


def tone(
    first_frame: int, frames: int, *, channels: int, sample_rate: int, freq_hz: float
) -> np.ndarray:
    """``frames`` x ``channels`` float32 sine; channel c plays ``freq_hz * (c + 1)`` at -6 dBFS."""
    t = (first_frame + np.arange(frames, dtype=np.float64))[:, None] / sample_rate
    f = freq_hz * np.arange(1, channels + 1, dtype=np.float64)[None, :]
    return (0.5 * np.sin(2 * np.pi * f * t)).astype(np.float32)
