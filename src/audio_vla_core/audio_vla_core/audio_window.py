"""Audio windows for the policy and the dataset: the samples ending at a time, gaps flagged.

Chunks are placed by their frame index (`first_frame`), and times are mapped to frames through
the stamp of the chunk that covers them, so a dropped chunk becomes zeros flagged invalid
instead of shifting everything after it.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class AudioWindow:
    samples: np.ndarray  # frames x channels float32; zeros where `valid` is False
    valid: np.ndarray  # bool per frame: False = gap, not yet captured, or already evicted
    end_frame: int  # frame index one past the window's last frame

    @property
    def complete(self) -> bool:
        return bool(self.valid.all())

    @property
    def missing_frames(self) -> int:
        return int((~self.valid).sum())


class AudioRing:
    """The most recent ``capacity_s`` of a chunked audio stream, addressable by time."""

    def __init__(self, sample_rate: int, channels: int, capacity_s: float = 5.0) -> None:
        if sample_rate <= 0 or channels <= 0:
            raise ValueError("sample_rate and channels must be > 0")
        self.sample_rate = sample_rate
        self.channels = channels
        self.capacity_frames = int(capacity_s * sample_rate)
        self._firsts: list[int] = []  # sorted first_frame of each stored chunk
        self._chunks: dict[int, tuple[int, np.ndarray]] = {}  # first_frame -> (stamp_ns, data)

    def __len__(self) -> int:
        return len(self._firsts)

    @property
    def last_frame(self) -> int | None:
        """One past the newest stored frame."""
        if not self._firsts:
            return None
        first = self._firsts[-1]
        return first + len(self._chunks[first][1])

    def add(self, first_frame: int, stamp_ns: int, samples: np.ndarray) -> None:
        """Store one chunk (frames x channels); a repeated ``first_frame`` replaces it."""
        if samples.ndim != 2 or samples.shape[1] != self.channels:
            raise ValueError(
                f"expected frames x {self.channels} samples, got shape {samples.shape}"
            )
        if first_frame not in self._chunks:
            bisect.insort(self._firsts, first_frame)
        self._chunks[first_frame] = (stamp_ns, np.asarray(samples, dtype=np.float32))
        newest = self.last_frame or 0
        while self._firsts and self._firsts[0] + len(self._chunks[self._firsts[0]][1]) <= (
            newest - self.capacity_frames
        ):
            del self._chunks[self._firsts.pop(0)]

    def frame_at(self, stamp_ns: int) -> int | None:
        """The frame index captured at ``stamp_ns``, from the newest chunk stamped at or before
        it (extrapolated past that chunk at the nominal rate); None before the first chunk."""
        stamps = [self._chunks[f][0] for f in self._firsts]
        i = bisect.bisect_right(stamps, stamp_ns) - 1
        if i < 0:
            return None
        first = self._firsts[i]
        return first + round((stamp_ns - stamps[i]) * self.sample_rate / 1e9)

    def window(self, end_ns: int, frames: int) -> AudioWindow:
        """The ``frames`` samples ending at ``end_ns`` (exclusive)."""
        end = self.frame_at(end_ns)
        if end is None:
            return AudioWindow(
                np.zeros((frames, self.channels), np.float32), np.zeros(frames, bool), 0
            )
        return self.window_frames(end, frames)

    def window_frames(self, end_frame: int, frames: int) -> AudioWindow:
        """The ``frames`` samples ending at frame ``end_frame`` (exclusive)."""
        start = end_frame - frames
        out = np.zeros((frames, self.channels), np.float32)
        valid = np.zeros(frames, bool)
        i = max(bisect.bisect_right(self._firsts, start) - 1, 0)
        for first in self._firsts[i:]:
            if first >= end_frame:
                break
            data = self._chunks[first][1]
            lo, hi = max(first, start), min(first + len(data), end_frame)
            if lo < hi:
                out[lo - start : hi - start] = data[lo - first : hi - first]
                valid[lo - start : hi - start] = True
        return AudioWindow(out, valid, end_frame)
