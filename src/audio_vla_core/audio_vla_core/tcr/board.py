"""Where the whiteboard is in a camera image, and its perspective-corrected (rectified) view.

The board is given by four corners of its writing surface, clockwise from the top-left in image
pixels (a calibration), or found in a frame of the clear board: the smooth bright region around
the image centre, bounded by where the brightness changes fast (the board's edge) rather than by
a brightness level, so a slow lighting gradient across the board does not matter. Scoring always
happens on the rectified board, whose pixels have a fixed physical size, so areas are in mm^2
whatever the camera's viewpoint.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from audio_vla_core.errors import AudioVlaError, ConfigError

# Detection: marker strokes narrower than this (as a fraction of the image's longer side) are
# closed away first, so writing does not split the board region.
_STROKE_CLOSE_FRACTION = 1 / 60
# Grey levels per pixel above which the smoothed image is at an edge (a lighting gradient across
# a board changes it by well under one level per pixel), and about half the width of the band of
# such pixels along a board edge.
_EDGE_SLOPE = 2.0
_EDGE_HALF_WIDTH = 3
_MIN_BOARD_FRACTION = 0.08  # of the image area
_MIN_QUAD_FILL = 0.93  # region area / fitted quadrilateral area
_MAX_OUTLINE_ON_IMAGE_EDGE = 0.05  # a board region touching the image border is not a board
# Smaller images hold no board with all four edges in view (the edge band alone is ~10 px).
_MIN_DETECT_PX = 32
# Corner coordinates beyond this are no camera's pixels (and would overflow float32 maths).
_MAX_CORNER_PX = 1e5


class WhiteboardError(AudioVlaError):
    """A frame cannot be scored (not an RGB image, wrong size, board not visible)."""


class BoardNotFound(WhiteboardError):
    """No whiteboard could be found in the frame; calibrated corners are needed."""


def check_rgb(image: np.ndarray) -> np.ndarray:
    """``image`` if it is HxWx3 uint8 with at least one pixel, else :class:`WhiteboardError`
    (OpenCV would fail deep inside on anything else, or silently rescale it)."""
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8 or image.size == 0:
        raise WhiteboardError(
            f"expected an RGB image with 8 bits per channel, got an array of shape "
            f"{image.shape} and type {image.dtype}"
        )
    return image


def corners_from_values(values: Sequence[float]) -> np.ndarray:
    """Eight numbers x1,y1..x4,y4 (clockwise from top-left) -> a validated (4, 2) array."""
    if len(values) != 8:
        raise ConfigError(
            f"board corners need 8 numbers (x1,y1,...,x4,y4 clockwise from top-left), "
            f"got {len(values)}"
        )
    try:
        corners = np.asarray(values, dtype=np.float64).reshape(4, 2)
    except (TypeError, ValueError):
        raise ConfigError(f"board corners must be numbers, got {list(values)}") from None
    if not np.all(np.abs(corners) <= _MAX_CORNER_PX):  # also false for NaN
        raise ConfigError(
            f"board corners must be finite pixel coordinates within +-{_MAX_CORNER_PX:g}, "
            f"got {list(values)}"
        )
    edges = np.roll(corners, -1, axis=0) - corners
    turns = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(
        edges, -1, axis=0
    )[:, 0]
    if not np.all(turns > 0):
        raise ConfigError(
            "board corners must form a convex quadrilateral listed clockwise from the top-left "
            f"(image y points down), got {corners.round(1).tolist()}"
        )
    return corners.astype(np.float32)


def parse_corners(text: str) -> np.ndarray:
    """``"x1,y1,x2,y2,x3,y3,x4,y4"`` -> (4, 2) corners."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ConfigError(
            f"board corners must be 8 comma-separated numbers, got {text!r}"
        ) from None
    return corners_from_values(values)


def order_corners(points: np.ndarray) -> np.ndarray:
    """Four points in any order -> clockwise from the top-left (image y down)."""
    pts = np.asarray(points, dtype=np.float32).reshape(4, 2)
    centre = pts.mean(axis=0)
    angles = np.arctan2(pts[:, 1] - centre[1], pts[:, 0] - centre[0])
    pts = pts[np.argsort(angles)]  # clockwise on screen, starting anywhere
    start = int(np.argmin(pts.sum(axis=1)))  # top-left: smallest x + y
    return np.roll(pts, -start, axis=0)


@dataclass(frozen=True)
class BoardView:
    """The homography from camera pixels to the rectified board (``mm_per_px`` per pixel)."""

    corners: np.ndarray
    width_px: int
    height_px: int

    @classmethod
    def create(
        cls, corners: np.ndarray, width_mm: float, height_mm: float, mm_per_px: float
    ) -> BoardView:
        return cls(corners, round(width_mm / mm_per_px), round(height_mm / mm_per_px))

    @property
    def homography(self) -> np.ndarray:
        w, h = self.width_px, self.height_px
        target = np.array([[0, 0], [w, 0], [w, h], [0, h]], dtype=np.float32)
        return cv2.getPerspectiveTransform(self.corners.astype(np.float32), target)

    def rectify(self, image: np.ndarray) -> np.ndarray:
        """The board, ``height_px`` x ``width_px``; any array layout (message views, BGR flips)."""
        return cv2.warpPerspective(
            np.ascontiguousarray(image), self.homography, (self.width_px, self.height_px),
            flags=cv2.INTER_LINEAR,
        )


def ellipse_kernel(size: int) -> np.ndarray:
    size = max(3, size | 1)
    return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))


def detect_board(rgb: np.ndarray) -> np.ndarray:
    """Corners (clockwise from top-left) of the whiteboard in a frame of the clear board.

    Raises :class:`BoardNotFound` with the reason when the image or the bright region around the
    centre is too small, or the region is not a quadrilateral (board partly hidden, bright wall
    touching it, ...), and :class:`WhiteboardError` when ``rgb`` is not an RGB image.
    """
    h, w = check_rgb(rgb).shape[:2]
    if min(h, w) < _MIN_DETECT_PX:
        raise BoardNotFound(
            f"no whiteboard found: a {w}x{h} image is too small to find one in (at least "
            f"{_MIN_DETECT_PX}x{_MIN_DETECT_PX} px); give the board corners"
        )
    gray = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2GRAY)
    surface = cv2.morphologyEx(
        gray, cv2.MORPH_CLOSE, ellipse_kernel(int(max(h, w) * _STROKE_CLOSE_FRACTION))
    )
    surface = cv2.GaussianBlur(surface.astype(np.float32), (0, 0), 2.0)
    # Board edges are where the smoothed brightness changes fast; a lighting gradient is slow.
    slope = cv2.magnitude(
        cv2.Sobel(surface, cv2.CV_32F, 1, 0, ksize=3), cv2.Sobel(surface, cv2.CV_32F, 0, 1, ksize=3)
    ) / 8.0
    smooth = (slope < _EDGE_SLOPE).astype(np.uint8)
    _, areas = cv2.connectedComponents(smooth, connectivity=4)
    window = np.where(smooth > 0, surface, 0)[h // 3 : 2 * h // 3, w // 3 : 2 * w // 3]
    sy, sx = np.unravel_index(int(np.argmax(window)), window.shape)
    seed = areas[sy + h // 3, sx + w // 3]
    # The edge band itself is left out of the region; grow it back by about half its width.
    region = (areas == seed).astype(np.uint8) * 255
    region = cv2.dilate(region, ellipse_kernel(2 * _EDGE_HALF_WIDTH + 1))
    area = int(np.count_nonzero(region))
    if area < _MIN_BOARD_FRACTION * h * w:
        raise BoardNotFound(
            f"no whiteboard found: the bright region at the image centre covers only "
            f"{100 * area / (h * w):.1f} % of the image; give the board corners"
        )
    contours, _ = cv2.findContours(region, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    outline = max(contours, key=cv2.contourArea).reshape(-1, 2)
    on_edge = np.mean((outline[:, 0] <= 0) | (outline[:, 0] >= w - 1) | (outline[:, 1] <= 0)
                      | (outline[:, 1] >= h - 1))
    if on_edge > _MAX_OUTLINE_ON_IMAGE_EDGE:
        raise BoardNotFound(
            "no whiteboard found: the bright region at the image centre runs off the image "
            "(all four board edges must be in view); give the board corners"
        )
    hull = cv2.convexHull(outline)
    perimeter = cv2.arcLength(hull, True)
    for eps in (0.01, 0.02, 0.03, 0.05, 0.08):
        quad = cv2.approxPolyDP(hull, eps * perimeter, True)
        if len(quad) == 4:
            break
    else:
        raise BoardNotFound(
            "no whiteboard found: the bright region at the image centre is not a "
            "quadrilateral; give the board corners"
        )
    fill = area / max(cv2.contourArea(quad), 1.0)
    if fill < _MIN_QUAD_FILL:
        raise BoardNotFound(
            f"no whiteboard found: the bright region fills only {100 * fill:.0f} % of its "
            "outline (board partly hidden?); give the board corners"
        )
    return _refine(order_corners(quad.reshape(4, 2)), outline.astype(np.float32))


def _refine(quad: np.ndarray, outline: np.ndarray) -> np.ndarray:
    """Intersect lines fitted to each side's outline points: the polygon fit picks outline
    vertices, which the smoothing has rounded off at the corners by a few pixels."""
    lines = []
    for a, b in zip(quad, np.roll(quad, -1, axis=0), strict=True):
        side = b - a
        length = float(np.hypot(*side))
        rel = outline - a
        along = rel @ side / length**2
        across = np.abs(rel[:, 0] * side[1] - rel[:, 1] * side[0]) / length
        near = outline[(along > 0.15) & (along < 0.85) & (across < 0.02 * length + 2)]
        if len(near) < 5:
            return quad
        vx, vy, x0, y0 = cv2.fitLine(near, cv2.DIST_HUBER, 0, 0.01, 0.01).ravel()
        lines.append((np.array([x0, y0]), np.array([vx, vy])))
    corners = []
    for i in range(4):
        (p1, d1), (p2, d2) = lines[i - 1], lines[i]  # the sides that meet at corner i
        system = np.column_stack([d1, -d2])
        if abs(np.linalg.det(system)) < 1e-6:
            return quad
        t, _ = np.linalg.solve(system, p2 - p1)
        corners.append(p1 + t * d1)
    return np.asarray(corners, dtype=np.float32)
