"""Configuration of the camera node (one ROS parameter per field)."""

from __future__ import annotations

from dataclasses import dataclass

from audio_vla_core.validation import (
    MAX_IMAGE_SIDE,
    check_name,
    check_period,
    check_range,
    check_rate,
)


@dataclass(frozen=True)
class CameraConfig:
    # A device index or path (/dev/video0), a video file, or a folder of images.
    source: str = "0"
    # Frames per second: requested from a device; the publishing pace for files and folders
    # (0 = the file's own rate).
    fps: float = 30.0
    width: int = 640
    height: int = 480
    loop: bool = False
    frame_id: str = "camera"
    fourcc: str = "MJPG"
    publish_compressed: bool = True
    jpeg_quality: int = 90
    # No frame for this long counts as a read timeout; a device is then reopened.
    read_timeout: float = 1.0
    diagnostics_period: float = 1.0

    def __post_init__(self) -> None:
        if not self.source:
            raise ValueError("parameter 'source' is empty: give a device, video file or folder")
        if self.fps != 0:
            check_rate("fps", self.fps)
        check_range("width", self.width, 1, MAX_IMAGE_SIDE)
        check_range("height", self.height, 1, MAX_IMAGE_SIDE)
        check_name("frame_id", self.frame_id)
        if len(self.fourcc) != 4 or not (self.fourcc.isascii() and self.fourcc.isprintable()):
            raise ValueError(f"fourcc must be 4 ASCII characters, got {self.fourcc!r}")
        if not 1 <= self.jpeg_quality <= 100:
            raise ValueError(f"jpeg_quality must be 1..100, got {self.jpeg_quality}")
        check_period("read_timeout", self.read_timeout)
        check_period("diagnostics_period", self.diagnostics_period)
