"""Capture statistics for diagnostics: counts since start, level and rate per report period."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from contact_mic.sources import CapturedBlock


def dbfs(value: float) -> float:
    return 20 * math.log10(value) if value > 0 else -math.inf


@dataclass
class CaptureStats:
    channels: int
    chunks: int = 0
    frames: int = 0
    lost_frames: int = 0
    gaps: int = 0
    _period_chunks: int = 0
    _period_sq: np.ndarray = field(init=False)
    _period_peak: np.ndarray = field(init=False)
    _period_frames: int = 0

    def __post_init__(self) -> None:
        self._period_sq = np.zeros(self.channels)
        self._period_peak = np.zeros(self.channels)

    def add(self, block: CapturedBlock) -> None:
        self.chunks += 1
        self.frames += len(block.data)
        if block.lost_frames:
            self.gaps += 1
            self.lost_frames += block.lost_frames
        self._period_chunks += 1
        self._period_frames += len(block.data)
        self._period_sq += np.square(block.data, dtype=np.float64).sum(axis=0)
        self._period_peak = np.maximum(self._period_peak, np.abs(block.data).max(axis=0))

    def period(self, seconds: float) -> dict[str, str]:
        """Key/values for this report period, then start a new period."""
        rms = np.sqrt(self._period_sq / max(self._period_frames, 1))
        values = {
            "rate_hz": f"{self._period_chunks / seconds:.2f}",
            "chunks": str(self.chunks),
            "lost_frames": str(self.lost_frames),
            "gaps": str(self.gaps),
            **{f"rms_dbfs_ch{i}": f"{dbfs(v):.1f}" for i, v in enumerate(rms)},
            **{f"peak_dbfs_ch{i}": f"{dbfs(v):.1f}" for i, v in enumerate(self._period_peak)},
        }
        self._period_chunks = self._period_frames = 0
        self._period_sq[:] = 0
        self._period_peak[:] = 0
        return values
