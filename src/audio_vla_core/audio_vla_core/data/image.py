"""sensor_msgs/Image -> uint8 H x W x 3 RGB, and the square resize the dataset applies."""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np

from audio_vla_core.data.errors import DatasetError

# encoding -> (channels in the message, conversion to RGB; None: already RGB)
ENCODINGS: dict[str, tuple[int, int | None]] = {
    "rgb8": (3, None),
    "bgr8": (3, cv2.COLOR_BGR2RGB),
    "mono8": (1, cv2.COLOR_GRAY2RGB),
}


def image_to_rgb(msg: Any) -> np.ndarray:
    """The pixels of an Image message as a contiguous uint8 ``H x W x 3`` RGB array."""
    try:
        channels, conversion = ENCODINGS[msg.encoding]
    except KeyError:
        raise DatasetError(f"image encoding {msg.encoding!r} is not supported "
                           f"(supported: {', '.join(ENCODINGS)})") from None
    height, width, step = int(msg.height), int(msg.width), int(msg.step)
    data = np.asarray(msg.data, dtype=np.uint8)
    if step < width * channels or data.size < height * step:
        raise DatasetError(f"image of {data.size} bytes is too short for {height} x {width} "
                           f"{msg.encoding} with row step {step}")
    pixels = data[: height * step].reshape(height, step)[:, : width * channels]
    pixels = pixels.reshape(height, width, channels)
    if conversion is None:
        return np.ascontiguousarray(pixels)
    return cv2.cvtColor(pixels, conversion)


def resize_square(image: np.ndarray, size: int) -> np.ndarray:
    """Area-averaged (antialiased) resize to ``size x size``, as the towers see a frame.

    A whole-number shrink (block averages, OpenCV's fast path) comes first, so the general
    area resampling runs on an image under twice the target: same result, half the time.
    """
    height, width = image.shape[:2]
    if (height, width) == (size, size):
        return image
    factor = min(height, width) // size
    if factor >= 2:
        image = cv2.resize(image, (width // factor, height // factor),
                           interpolation=cv2.INTER_AREA)
    return cv2.resize(image, (size, size), interpolation=cv2.INTER_AREA)
