"""Whiteboard marks as ink on a texel grid, and erasing them where the eraser presses.

Pure: no MuJoCo, no ROS. The grid is the board texture: columns run along world x from the
board's far edge (x min), rows along world y from its +y edge, ``texel_m`` metres each. A
texel's ink is its coverage in [0, 1]; where the eraser's pad lies on the board with at least
``min_force_n`` of normal force, ink falls by ``dt / erase_time_s`` per step (a felt eraser needs a
few passes, not one touch). The texture the renderer shows is white blended towards each
texel's marker colour by its ink.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

# Marker colours as the board texture shows them (sRGB, 0-255), close to what
# audio_vla_core.tcr.inks expects a camera to see of red and black whiteboard markers.
MARKER_RGB: dict[str, tuple[int, int, int]] = {"red": (217, 64, 60), "black": (52, 52, 56)}
_WHITE = np.array((255, 255, 255), dtype=np.float32)
_MARK = 0.5  # ink above this counts as a mark


@dataclass(frozen=True)
class EraseConfig:
    min_force_n: float = 1.0  # pad normal force below this wipes nothing
    erase_time_s: float = 0.12  # contact time under the pad that removes a texel's ink

    def __post_init__(self) -> None:
        if self.min_force_n < 0 or self.erase_time_s <= 0:
            raise ValueError("erasing needs min_force_n >= 0 and erase_time_s > 0")


class MarkBoard:
    """Ink per texel of a board ``size`` (x, y metres) centred at ``center`` (x, y)."""

    def __init__(self, shape: tuple[int, int], center: Sequence[float], size: Sequence[float],
                 config: EraseConfig | None = None) -> None:
        self.rows, self.cols = shape
        self.center = (float(center[0]), float(center[1]))
        self.size = (float(size[0]), float(size[1]))
        self.config = config or EraseConfig()
        self.ink = np.zeros(shape, dtype=np.float32)
        self.colour = np.zeros((*shape, 3), dtype=np.float32)
        self.texel_area_m2 = (self.size[0] / self.cols) * (self.size[1] / self.rows)
        self.version = 0  # bumped on every change, so a renderer re-uploads only when needed

    # --- coordinates -----------------------------------------------------------------------------

    def to_texel(self, xy: np.ndarray) -> np.ndarray:
        """World (x, y) points (N x 2) -> (col, row) texel coordinates (float)."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        x0 = self.center[0] - self.size[0] / 2
        y1 = self.center[1] + self.size[1] / 2
        col = (xy[:, 0] - x0) / self.size[0] * self.cols
        row = (y1 - xy[:, 1]) / self.size[1] * self.rows
        return np.stack([col, row], axis=1)

    def to_world(self, colrow: np.ndarray) -> np.ndarray:
        colrow = np.asarray(colrow, dtype=float).reshape(-1, 2)
        x = self.center[0] - self.size[0] / 2 + colrow[:, 0] / self.cols * self.size[0]
        y = self.center[1] + self.size[1] / 2 - colrow[:, 1] / self.rows * self.size[1]
        return np.stack([x, y], axis=1)

    # --- drawing ---------------------------------------------------------------------------------

    def draw_stroke(self, points_xy: Sequence[Sequence[float]], width_m: float,
                    marker: str) -> None:
        """A polyline stroke of ``marker`` colour, ``width_m`` wide, in world coordinates."""
        if marker not in MARKER_RGB:
            raise ValueError(f"unknown marker {marker!r}; known: {', '.join(MARKER_RGB)}")
        centre = np.full((self.rows, self.cols), 255, dtype=np.uint8)
        pts = np.round(self.to_texel(np.asarray(points_xy)) * 16).astype(np.int32)
        cv2.polylines(centre, [pts], False, 0, 1, cv2.LINE_8, shift=4)
        # Coverage from the distance to the stroke's centre line: full inside half the width,
        # a one-texel ramp at the edge (anti-aliased, and the area comes out as drawn).
        distance = cv2.distanceTransform(centre, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        half = width_m / 2 / (self.size[0] / self.cols)
        coverage = np.clip(half + 0.5 - distance, 0.0, 1.0).astype(np.float32)
        self.colour[coverage > 0] = MARKER_RGB[marker]
        self.ink = np.maximum(self.ink, coverage)
        self.version += 1

    def draw_default_marks(self, seed: int = 0, region: Sequence[float] | None = None) -> None:
        """A few wavy red and black strokes inside ``region`` (x0, y0, x1, y1 world metres; by
        default the middle of the board), reproducible from ``seed``."""
        rng = np.random.default_rng(seed)
        cx, cy = self.center
        sx, sy = self.size
        x0, y0, x1, y1 = region or (cx - sx * 0.25, cy - sy * 0.3, cx + sx * 0.25, cy + sy * 0.3)
        for k in range(4):
            y = np.linspace(y0, y1, 24)
            base = x0 + (x1 - x0) * (k + 0.5) / 4
            x = base + 0.012 * np.sin(y * rng.uniform(25, 45) + rng.uniform(0, 6.28))
            self.draw_stroke(np.stack([x, y], axis=1), 0.006, ("red", "black")[k % 2])

    # --- erasing ---------------------------------------------------------------------------------

    def erase(self, pad_xy: np.ndarray, normal_force_n: float, dt: float) -> float:
        """Wipe under the pad's outline (world x, y corners, N x 2) for ``dt`` s; returns the mark
        area (m^2) removed in this call."""
        if normal_force_n < self.config.min_force_n or dt <= 0:
            return 0.0
        mask = np.zeros((self.rows, self.cols), dtype=np.uint8)
        pts = np.round(self.to_texel(pad_xy) * 16).astype(np.int32)
        cv2.fillConvexPoly(mask, cv2.convexHull(pts), 1, cv2.LINE_8, shift=4)
        under = mask.astype(bool) & (self.ink > 0)
        if not under.any():
            return 0.0
        before = self.mark_area_m2()
        self.ink[under] = np.maximum(self.ink[under] - dt / self.config.erase_time_s, 0.0)
        self.version += 1
        return before - self.mark_area_m2()

    # --- what is left ----------------------------------------------------------------------------

    def mark_area_m2(self) -> float:
        return float(np.count_nonzero(self.ink > _MARK)) * self.texel_area_m2

    def texture_rgb(self) -> np.ndarray:
        """rows x cols x 3 uint8: the board as the renderer shows it."""
        ink = self.ink[..., None]
        return (_WHITE * (1.0 - ink) + self.colour * ink).astype(np.uint8)
