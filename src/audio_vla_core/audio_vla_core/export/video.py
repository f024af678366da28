"""Episode frames appended to mp4 files (OpenCV's FFmpeg writer, MPEG-4 part 2: the codec
its wheels can encode; LeRobot's decoders read it)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from audio_vla_core.data.errors import DatasetError

FOURCC = "mp4v"
CODEC = "mpeg4"  # the FFmpeg name LeRobot's info.json records
PIX_FMT = "yuv420p"


class Mp4Writer:
    """RGB frames of one size to one mp4 file; ``frames`` counts what was written."""

    def __init__(self, path: Path, fps: int, height: int, width: int) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self.shape = (height, width, 3)
        self.frames = 0
        self._writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*FOURCC), fps,
                                       (width, height))
        if not self._writer.isOpened():
            raise DatasetError(f"OpenCV cannot write {FOURCC} video to {path}")

    def write(self, rgb: np.ndarray) -> None:
        if rgb.shape != self.shape:
            raise DatasetError(f"{self.path}: a {rgb.shape[1]}x{rgb.shape[0]} frame in a "
                               f"{self.shape[1]}x{self.shape[0]} video (camera size changed)")
        self._writer.write(cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
        self.frames += 1

    def close(self) -> None:
        """Finish the file; safe to repeat."""
        writer, self._writer = self._writer, None
        if writer is not None:
            writer.release()

    def size_mb(self) -> float:
        return self.path.stat().st_size / 2**20 if self.path.exists() else 0.0
