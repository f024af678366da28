"""Whiteboard scorer: how much of the marks present at episode start have been erased.

Each frame is rectified to the board (fixed mm per pixel) and divided by the board's lighting,
estimated once from the baseline (the clear-of-arm board at episode start) by a morphological
closing that removes the strokes and keeps the smooth illumination, so colours are relative to
the board's white everywhere and a lighting gradient cancels out. Later frames are divided by
the same lighting, corrected by a per-channel gain measured on the clean board.

Erasing can only move a pixel from its baseline colour towards white. A pixel whose colour is not
on that segment (darker than at the start, another hue, a different grey over clean board) is
covered by something: the eraser, the arm, their shadow. Such pixels, grouped into blobs, with
their holes filled and a safety margin, form the occlusion mask. The board is divided into
cells; a cell touched by the occlusion mask keeps the state it had when last seen, so the arm
resting on erased ink (or on ink not erased yet) changes nothing. Progress is the baseline mark
area no longer present: baseline mark pixels that are now closer to white than to their own
starting colour.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np

from audio_vla_core.errors import ConfigError
from audio_vla_core.tcr.board import (
    BoardView,
    WhiteboardError,
    check_rgb,
    corners_from_values,
    detect_board,
    ellipse_kernel,
)
from audio_vla_core.tcr.inks import InkClassifier, parse_ink

# Lighting is estimated with a closing this wide: wider than any marker stroke, so strokes are
# removed, and narrow enough to follow a lamp's falloff across the board.
_LIGHTING_KERNEL_MM = 31.0
# A pixel is covered when its colour is further than this (largest channel difference, in units
# of the board's white) from the segment between its starting colour and white. Erasing residue
# and camera noise stay well below; a grey eraser body over clean board is above.
_OCCLUSION_RESIDUAL = 0.18
# Covered pixels are first opened with this kernel (misregistered stroke edges are thin) ...
_OCCLUSION_OPEN_MM = 5.0
# ... and only blobs of at least this area count as an occluder (specks of smeared ink do not).
_OCCLUDER_MIN_MM2 = 300.0
# Clean board at baseline: every channel within this band around the board's white.
_WHITE_BAND = (0.85, 1.15)
_MIN_WHITE_FRACTION = 0.2  # of the board region at baseline, or the corners are wrong
_GAIN_SAMPLES = 20000
_MAX_BOARD_PX = 4000  # per side of the rectified board: each frame makes a dozen such arrays


@dataclass(frozen=True)
class WhiteboardConfig:
    """What the scorer needs to know about the board; also ROS parameters of ``tcr_node``."""

    # Writing-surface corners in the camera image: x1,y1,...,x4,y4 clockwise from the top-left,
    # in pixels. Empty: the board is detected in the first frames of each episode.
    board_corners: tuple[float, ...] = ()
    board_width_mm: float = 600.0
    board_height_mm: float = 450.0
    # Resolution of the rectified board the scoring runs on.
    mm_per_px: float = 1.0
    # Band along the board's edge that is not scored (frame, small corner errors).
    border_mm: float = 10.0
    # Marker colours to erase: names (red, black, blue, green) or "r,g,b" relative to white.
    markers: tuple[str, ...] = ("red", "black")
    # Largest distance (relative RGB) of a mark pixel from the line running from the board's
    # white through its marker colour (partly covered pixels lie on that line).
    colour_tolerance: float = 0.3
    # Occlusion is decided per cell of this size; an occluded cell keeps its last seen state.
    cell_mm: float = 20.0
    # Margin added around a detected occluder (its unseen rim, shadow, motion blur).
    occlusion_margin_mm: float = 15.0
    # Frames of the clear board whose per-pixel median is the baseline.
    baseline_frames: int = 5

    def __post_init__(self) -> None:
        if self.board_corners:
            corners_from_values(self.board_corners)
        numbers = {name: getattr(self, name) for name in (
            "board_width_mm", "board_height_mm", "mm_per_px", "border_mm", "colour_tolerance",
            "cell_mm", "occlusion_margin_mm")}
        for name, value in numbers.items():
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ConfigError(f"{name} must be a finite number, got {value!r}")
        if min(self.board_width_mm, self.board_height_mm, self.mm_per_px) <= 0:
            raise ConfigError("board_width_mm, board_height_mm and mm_per_px must be > 0")
        if min(self.board_width_mm, self.board_height_mm) / self.mm_per_px < 50:
            raise ConfigError("the rectified board must be at least 50 px on each side")
        if max(self.board_width_mm, self.board_height_mm) / self.mm_per_px > _MAX_BOARD_PX:
            raise ConfigError(
                f"the rectified board must be at most {_MAX_BOARD_PX} px on each side: "
                f"{self.board_width_mm:g}x{self.board_height_mm:g} mm at "
                f"{self.mm_per_px:g} mm_per_px is too large"
            )
        if not 0 <= 2 * self.border_mm < min(self.board_width_mm, self.board_height_mm):
            raise ConfigError("border_mm must be >= 0 and leave part of the board to score")
        if self.cell_mm < self.mm_per_px or self.occlusion_margin_mm < 0:
            raise ConfigError("cell_mm must be >= mm_per_px and occlusion_margin_mm >= 0")
        if not 0 < self.colour_tolerance < 1:
            raise ConfigError(f"colour_tolerance must be in (0, 1), got {self.colour_tolerance}")
        if self.baseline_frames < 1:
            raise ConfigError("baseline_frames must be >= 1")
        if not self.markers:
            raise ConfigError("markers is empty: name at least one marker colour")
        for marker in self.markers:
            parse_ink(marker)

    def px(self, mm: float) -> int:
        return max(1, round(mm / self.mm_per_px))


@dataclass(frozen=True)
class WhiteboardProgress:
    """Areas in mm^2 on the board; cells are the occlusion bookkeeping units."""

    marks_mm2: float
    erased_mm2: float
    occluded_cells: int
    cells: int

    @property
    def erased_fraction(self) -> float:
        return self.erased_mm2 / self.marks_mm2 if self.marks_mm2 > 0 else 0.0


class CellGrid:
    """Sums of a per-pixel mask over square cells (the last row and column may be partial)."""

    def __init__(self, height: int, width: int, cell_px: int) -> None:
        self.cell = cell_px
        self.shape = (math.ceil(height / cell_px), math.ceil(width / cell_px))
        self._pad = (self.shape[0] * cell_px - height, self.shape[1] * cell_px - width)

    @property
    def count(self) -> int:
        return self.shape[0] * self.shape[1]

    def sums(self, mask: np.ndarray) -> np.ndarray:
        padded = np.pad(mask, ((0, self._pad[0]), (0, self._pad[1])))
        gh, gw = self.shape
        return padded.reshape(gh, self.cell, gw, self.cell).sum(axis=(1, 3), dtype=np.int64)


@dataclass(frozen=True)
class Baseline:
    """The board at episode start: its lighting, colours, and which pixels are marks."""

    view: BoardView
    frame_shape: tuple[int, ...]
    lighting: np.ndarray  # HxWx3 float32: dividing by it makes the clean board 1.0
    reflectance: np.ndarray  # HxWx3 float32, relative to the board's white
    marks: np.ndarray  # HxW bool: the marks to erase
    white_sample: np.ndarray  # flat indices of clean-board pixels, to measure a frame's gain on
    to_white: np.ndarray = field(init=False)  # HxWx3: the direction erasing moves each pixel
    inv_norm: np.ndarray = field(init=False)  # HxW: 1 / |to_white|^2 (bounded for white pixels)

    def __post_init__(self) -> None:
        to_white = 1.0 - self.reflectance
        norm = cv2.transform(cv2.multiply(to_white, to_white), np.ones((1, 3), np.float32))
        object.__setattr__(self, "to_white", to_white)
        object.__setattr__(self, "inv_norm", 1.0 / np.maximum(norm, 0.02))


def _board_view(frame: np.ndarray, config: WhiteboardConfig) -> BoardView:
    corners = (
        corners_from_values(config.board_corners) if config.board_corners else detect_board(frame)
    )
    h, w = frame.shape[:2]
    slack = 2.0
    if np.any(corners < -slack) or np.any(corners[:, 0] > w - 1 + slack) or np.any(
        corners[:, 1] > h - 1 + slack
    ):
        raise WhiteboardError(
            f"board corners {corners.round(1).tolist()} reach outside the {w}x{h} frame"
        )
    return BoardView.create(corners, config.board_width_mm, config.board_height_mm,
                            config.mm_per_px)


def make_baseline(
    frames: Sequence[np.ndarray], config: WhiteboardConfig, inks: InkClassifier
) -> Baseline:
    """Baseline from the per-pixel median of frames of the clear board (RGB uint8)."""
    frame = frames[0] if len(frames) == 1 else np.median(np.stack(frames), axis=0).astype(np.uint8)
    view = _board_view(frame, config)
    board = view.rectify(frame).astype(np.float32)
    lighting = cv2.morphologyEx(
        board, cv2.MORPH_CLOSE, ellipse_kernel(config.px(_LIGHTING_KERNEL_MM))
    )
    lighting = np.maximum(cv2.GaussianBlur(lighting, (0, 0), config.px(3.0)), 1.0)
    reflectance = board / lighting
    bright = reflectance.min(axis=2) > _WHITE_BAND[0]
    if bright.mean() < _MIN_WHITE_FRACTION:
        raise WhiteboardError(
            f"only {100 * bright.mean():.0f} % of the board region looks like clean board; "
            "check the board corners (or that the board is in view)"
        )
    gain = np.median(reflectance[bright], axis=0)
    lighting *= gain
    reflectance /= gain
    white = np.all((reflectance > _WHITE_BAND[0]) & (reflectance < _WHITE_BAND[1]), axis=2)
    white_sample = np.flatnonzero(white)[:: max(1, int(white.sum()) // _GAIN_SAMPLES)]
    marks = inks.classify(reflectance) >= 0
    border = config.px(config.border_mm)
    if border:
        marks[:border], marks[-border:], marks[:, :border], marks[:, -border:] = (
            False, False, False, False)
    return Baseline(view, frame.shape, lighting, reflectance, marks, white_sample)


@dataclass(frozen=True)
class FrameAnalysis:
    remaining: np.ndarray  # HxW bool: baseline mark pixels still marked
    occluded: np.ndarray  # HxW bool: covered by something (with margin)


def analyse(frame: np.ndarray, baseline: Baseline, config: WhiteboardConfig) -> FrameAnalysis:
    """Which baseline marks remain in ``frame`` and which parts of the board are covered."""
    frame = check_rgb(frame)
    if frame.shape != baseline.frame_shape:
        raise WhiteboardError(
            f"frame is {frame.shape[1]}x{frame.shape[0]}, the episode's baseline was "
            f"{baseline.frame_shape[1]}x{baseline.frame_shape[0]}"
        )
    raw = cv2.divide(baseline.view.rectify(frame).astype(np.float32), baseline.lighting)
    # The median over clean board tolerates an occluder on up to half of it.
    gain = np.median(raw.reshape(-1, 3)[baseline.white_sample], axis=0)
    if np.any(gain < 0.2):
        raise WhiteboardError("the board is not visible (frame far darker than the baseline)")
    change = cv2.subtract(cv2.multiply(raw, (1.0 / gain).astype(np.float32).reshape(1, 1, 3)),
                          baseline.reflectance)
    # How far along the way from its starting colour to white each pixel is (0 as at the start,
    # 1 white), and how far off that way it lies.
    along = cv2.multiply(
        cv2.transform(cv2.multiply(change, baseline.to_white), np.ones((1, 3), np.float32)),
        baseline.inv_norm,
    )
    on_segment = cv2.multiply(baseline.to_white, cv2.merge([np.clip(along, 0.0, 1.0)] * 3))
    off = cv2.absdiff(change, on_segment)
    off_segment = cv2.max(cv2.max(off[..., 0], off[..., 1]), off[..., 2])
    return FrameAnalysis(
        remaining=baseline.marks & (along < 0.5),
        occluded=occlusion_mask(off_segment > _OCCLUSION_RESIDUAL, config),
    )


def occlusion_mask(covered: np.ndarray, config: WhiteboardConfig) -> np.ndarray:
    """Covered pixels -> occluder blobs: opened, large enough, holes filled, with a margin."""
    blobs = cv2.morphologyEx(
        covered.astype(np.uint8), cv2.MORPH_OPEN, ellipse_kernel(config.px(_OCCLUSION_OPEN_MM))
    )
    count, labels, stats, _ = cv2.connectedComponentsWithStats(blobs, connectivity=8)
    min_area = _OCCLUDER_MIN_MM2 / config.mm_per_px**2
    keep = np.zeros(count, np.uint8)
    keep[1:] = np.where(stats[1:, cv2.CC_STAT_AREA] >= min_area, 255, 0)
    blobs = keep[labels]
    contours, _ = cv2.findContours(blobs, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    cv2.drawContours(blobs, contours, -1, 255, thickness=cv2.FILLED)
    margin = config.px(config.occlusion_margin_mm)
    if margin:
        blobs = cv2.dilate(blobs, ellipse_kernel(2 * margin + 1))
    return blobs > 0


class WhiteboardTracker:
    """One episode: the baseline from the first frames, then per-cell state over later frames."""

    def __init__(self, config: WhiteboardConfig) -> None:
        self.config = config
        self._inks = InkClassifier([parse_ink(m) for m in config.markers],
                                   config.colour_tolerance)
        self._pending: list[np.ndarray] = []
        self.baseline: Baseline | None = None
        self._grid: CellGrid | None = None
        self._cell_marks = np.zeros((0, 0), np.int64)
        self._cell_remaining = np.zeros((0, 0), np.int64)
        self._occluded_cells = 0

    def observe(self, frame: np.ndarray) -> WhiteboardProgress | None:
        """Feed one RGB frame; the progress so far, or None while the baseline is being built.

        A frame in which no board is found while building the baseline raises
        :class:`BoardNotFound` and the baseline starts over with the next frames.
        """
        frame = check_rgb(frame)
        if self.baseline is None:
            if self._pending and frame.shape != self._pending[0].shape:
                self._pending = []  # the camera changed mode: start the baseline over
            self._pending.append(frame.copy())
            if len(self._pending) < self.config.baseline_frames:
                return None
            pending, self._pending = self._pending, []
            self._start(make_baseline(pending, self.config, self._inks))
            return self.progress
        analysis = analyse(frame, self.baseline, self.config)
        assert self._grid is not None
        visible = self._grid.sums(analysis.occluded) == 0
        self._cell_remaining[visible] = self._grid.sums(analysis.remaining)[visible]
        self._occluded_cells = int(np.count_nonzero(~visible))
        return self.progress

    def _start(self, baseline: Baseline) -> None:
        self.baseline = baseline
        h, w = baseline.marks.shape
        self._grid = CellGrid(h, w, self.config.px(self.config.cell_mm))
        self._cell_marks = self._grid.sums(baseline.marks)
        self._cell_remaining = self._cell_marks.copy()

    @property
    def progress(self) -> WhiteboardProgress | None:
        if self._grid is None:
            return None
        px_mm2 = self.config.mm_per_px**2
        return WhiteboardProgress(
            marks_mm2=float(self._cell_marks.sum()) * px_mm2,
            erased_mm2=float((self._cell_marks - self._cell_remaining).sum()) * px_mm2,
            occluded_cells=self._occluded_cells,
            cells=self._grid.count,
        )

