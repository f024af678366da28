"""Marker colours, and which pixels of a normalised board image are marks of those colours.

Colours are reflectances *relative to the board's own white, as the camera encodes them*
(0 = black, 1 = the clean board), after the lighting has been divided out. That makes one
reference colour valid across the board under a lighting gradient, and lets an operator
calibrate a custom marker by reading its value off a frame (``"0.8,0.3,0.3"``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from audio_vla_core.errors import ConfigError

# Named marker colours (relative RGB, camera-encoded). Whiteboard markers look much lighter to
# a camera than their printed swatches: even black ink lets some of the board through.
INKS: dict[str, tuple[float, float, float]] = {
    "black": (0.25, 0.25, 0.27),
    "red": (0.85, 0.30, 0.28),
    "blue": (0.25, 0.35, 0.70),
    "green": (0.25, 0.60, 0.40),
}


@dataclass(frozen=True)
class Ink:
    name: str
    rgb: tuple[float, float, float]


def parse_ink(spec: str) -> Ink:
    """A name from :data:`INKS`, or ``"r,g,b"`` relative reflectances in [0, 1]."""
    name = spec.strip().lower()
    if name in INKS:
        return Ink(name, INKS[name])
    try:
        values = tuple(float(v) for v in name.split(","))
    except ValueError:
        values = ()
    if len(values) != 3 or not all(0.0 <= v <= 1.0 for v in values):
        raise ConfigError(
            f"marker colour {spec!r} is neither one of {', '.join(INKS)} nor 'r,g,b' with "
            "values in 0..1 (relative to the board's white)"
        )
    return Ink(name, values)  # type: ignore[arg-type]


class InkClassifier:
    """Which marker, if any, covers each pixel.

    A pixel partly covered by ink (a stroke's blurred edge) is a mix of white and the ink's
    colour, so it lies on the segment from white towards that colour. A pixel is a mark of the
    ink whose ray from white it lies closest to, within ``tolerance``, once it is at least half
    way along: counting half-covered pixels as marks makes the measured stroke width unbiased.
    """

    def __init__(self, inks: Sequence[Ink], tolerance: float) -> None:
        if not inks:
            raise ConfigError("at least one marker colour is needed")
        self.inks = tuple(inks)
        self.tolerance = tolerance
        self._directions = np.array([ink.rgb for ink in inks], dtype=np.float32) - 1.0

    def classify(self, reflectance: np.ndarray) -> np.ndarray:
        """HxW int8: the index of the covering ink, or -1 for board and anything else."""
        offset = reflectance.reshape(-1, 3) - 1.0
        d = self._directions
        along = offset @ d.T / np.einsum("kc,kc->k", d, d)  # N x K: 0 white, 1 the ink itself
        across = np.linalg.norm(offset[:, None, :] - along[..., None] * d[None], axis=2)
        across[along < 0.5] = np.inf
        nearest = np.argmin(across, axis=1)
        matched = across[np.arange(len(offset)), nearest] < self.tolerance
        return np.where(matched, nearest, -1).astype(np.int8).reshape(reflectance.shape[:2])
