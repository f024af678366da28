"""Frame sources: a V4L2 camera, a video file or an image folder, all giving RGB frames.

`open_source` picks the kind from the ``source`` string. Devices deliver at their own pace;
files and folders are paced here at ``fps``, skipping frames when the reader falls behind (counted
as drops) so that playback keeps real time. A frame that is no 8-bit gray, BGR or BGRA image (or
an image file that does not decode) is rejected: counted in ``rejected``, logged the first time
for each reason, and ``read`` returns None for it; reading goes on with the next frame.
"""

from __future__ import annotations

import abc
import logging
import math
import time
from pathlib import Path

import cv2
import numpy as np

from audio_vla_core.camera.config import CameraConfig
from audio_vla_core.errors import AudioVlaError, ConfigError
from audio_vla_core.resource import Resource

log = logging.getLogger(__name__)

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")
_TO_RGB = {1: cv2.COLOR_GRAY2RGB, 3: cv2.COLOR_BGR2RGB, 4: cv2.COLOR_BGRA2RGB}  # by channels
_MAX_INDEX = 2**31 - 1  # OpenCV takes a device index as a C int


class CameraError(AudioVlaError):
    """A camera could not be opened or stopped delivering."""


class FrameSource(Resource):
    def __init__(self, config: CameraConfig) -> None:
        self.config = config
        self.dropped = 0
        self.rejected = 0
        self.finished = False
        self._reasons: set[str] = set()

    @abc.abstractmethod
    def read(self) -> np.ndarray | None:
        """The next RGB frame (height x width x 3 uint8), or None if none came."""

    @property
    @abc.abstractmethod
    def description(self) -> str: ...

    def _fit(self, frame: np.ndarray | None) -> np.ndarray | None:
        """A decoded frame as configured-size RGB, or None (rejected) if it is not an image."""
        if not isinstance(frame, np.ndarray) or frame.size == 0:
            return self._reject("no image data")
        if frame.dtype != np.uint8:
            return self._reject(f"{frame.dtype} pixels, not 8-bit")
        channels = frame.shape[2] if frame.ndim == 3 else 1
        if frame.ndim not in (2, 3) or channels not in _TO_RGB:
            return self._reject(f"shape {frame.shape}, not height x width x 1, 3 or 4 channels")
        c = self.config
        if frame.shape[:2] != (c.height, c.width):
            frame = cv2.resize(frame, (c.width, c.height), interpolation=cv2.INTER_AREA)
        return cv2.cvtColor(frame, _TO_RGB[channels])

    def _reject(self, reason: str) -> None:
        self.rejected += 1
        if reason not in self._reasons:  # the count is in the diagnostics; log each kind once
            self._reasons.add(reason)
            log.warning("%s: frame rejected: %s", self.description, reason)


class _Paced(FrameSource):
    """Frames from storage, released on a fixed schedule of ``1 / rate`` seconds."""

    rate: float = 30.0

    def _start_clock(self) -> None:
        self._t0 = time.monotonic()
        self._index = 0  # frames released so far, including skipped ones

    def _wait_turn(self) -> int:
        """Sleep until the next frame is due; the number of frames to skip to catch up."""
        due = self._t0 + self._index / self.rate
        now = time.monotonic()
        if now < due:
            time.sleep(due - now)
            return 0
        behind = int((now - due) * self.rate)
        self.dropped += behind
        self._index += behind
        return behind


class VideoFileSource(_Paced):
    def __init__(self, config: CameraConfig) -> None:
        super().__init__(config)
        self._path = Path(config.source)
        self._capture: cv2.VideoCapture | None = None

    @property
    def description(self) -> str:
        return f"video file '{self._path}'"

    def open(self) -> None:
        self._capture = cv2.VideoCapture(str(self._path))
        if not self._capture.isOpened():
            raise ConfigError(f"cannot decode video file {self._path}")
        self.rate = self.config.fps or self._file_rate(self._capture)
        self._start_clock()

    def _file_rate(self, capture: cv2.VideoCapture) -> float:
        """The file's own frame rate; 30 fps if it names none (OpenCV gives 0, -1 or NaN)."""
        rate = capture.get(cv2.CAP_PROP_FPS)
        if math.isfinite(rate) and rate > 0:
            return rate
        log.warning("%s names no frame rate (%r): playing it at 30 fps; set the 'fps' "
                    "parameter for another pace", self.description, rate)
        return 30.0

    def read(self) -> np.ndarray | None:
        if self.finished or self._capture is None:
            return None
        for _ in range(self._wait_turn() + 1):
            ok, frame = self._capture.read()
            if not ok and self.config.loop:
                self._capture.set(cv2.CAP_PROP_POS_FRAMES, 0)
                ok, frame = self._capture.read()
            if not ok:
                self.finished = True
                return None
        self._index += 1
        return self._fit(frame)

    def close(self) -> None:
        capture, self._capture = self._capture, None
        if capture is not None:
            capture.release()


class ImageFolderSource(_Paced):
    def __init__(self, config: CameraConfig) -> None:
        super().__init__(config)
        self._folder = Path(config.source)
        self._files: list[Path] = []
        self._next = 0

    @property
    def description(self) -> str:
        return f"image folder '{self._folder}' ({len(self._files)} images)"

    def open(self) -> None:
        self._files = sorted(
            p for p in self._folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES
        )
        if not self._files:
            raise ConfigError(f"{self._folder} holds no images ({', '.join(IMAGE_SUFFIXES)})")
        self.rate = self.config.fps or 30.0
        self._next = 0
        self._start_clock()

    def read(self) -> np.ndarray | None:
        if self.finished:
            return None
        self._next += self._wait_turn()
        if self._next >= len(self._files):
            if not self.config.loop:
                self.finished = True
                return None
            self._next %= len(self._files)
        path = self._files[self._next]
        self._next += 1
        self._index += 1
        frame = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if frame is None:
            return self._reject(f"cannot decode image {path.name}")
        return self._fit(frame)

    def close(self) -> None:
        self._files = []


class DeviceSource(FrameSource):
    """A V4L2 camera asked for ``fourcc`` at width x height and fps."""

    def __init__(self, config: CameraConfig) -> None:
        super().__init__(config)
        src = config.source
        self._device: int | str = _device_index(src) if _is_index(src) else src
        self._capture: cv2.VideoCapture | None = None
        self._last: float | None = None
        self.granted = ""

    @property
    def description(self) -> str:
        return f"camera {self._device}"

    def open(self) -> None:
        c = self.config
        capture = cv2.VideoCapture(self._device, cv2.CAP_V4L2)
        if not capture.isOpened():
            raise CameraError(f"cannot open camera {self._device} (V4L2)")
        capture.set(cv2.CAP_PROP_FOURCC, cv2.VideoWriter_fourcc(*c.fourcc))
        capture.set(cv2.CAP_PROP_FRAME_WIDTH, c.width)
        capture.set(cv2.CAP_PROP_FRAME_HEIGHT, c.height)
        capture.set(cv2.CAP_PROP_FPS, c.fps)
        width = int(capture.get(cv2.CAP_PROP_FRAME_WIDTH))
        height = int(capture.get(cv2.CAP_PROP_FRAME_HEIGHT))
        self.granted = f"{width}x{height} at {capture.get(cv2.CAP_PROP_FPS):g} fps"
        self._capture = capture
        self._last = None

    def read(self) -> np.ndarray | None:
        if self._capture is None:
            return None
        ok, frame = self._capture.read()
        if not ok:
            return None
        now = time.monotonic()
        if self._last is not None and self.config.fps:
            # A device drops frames silently: count the periods that went by without one.
            self.dropped += max(0, round((now - self._last) * self.config.fps) - 1)
        self._last = now
        return self._fit(frame)

    def close(self) -> None:
        capture, self._capture = self._capture, None
        if capture is not None:
            capture.release()


def _is_index(source: str) -> bool:
    return source.isascii() and source.isdigit()  # str.isdigit alone also takes "²" or "٣"


def _device_index(source: str) -> int:
    index = int(source) if len(source) <= 10 else _MAX_INDEX + 1
    if index > _MAX_INDEX:
        raise ConfigError(f"camera index {source[:20]} is out of range (0..{_MAX_INDEX})")
    return index


def open_source(config: CameraConfig) -> FrameSource:
    """The source kind ``config.source`` names, opened."""
    src = config.source
    path = Path(src)
    if _is_index(src) or src.startswith("/dev/"):
        source: FrameSource = DeviceSource(config)
    elif path.is_dir():
        source = ImageFolderSource(config)
    elif path.is_file():
        source = VideoFileSource(config)
    else:
        raise ConfigError(f"camera source '{src}' is not a device, a video file or a folder")
    source.open()
    return source
