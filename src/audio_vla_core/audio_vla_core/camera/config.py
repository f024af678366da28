"""Configuration of the camera node (one ROS parameter per field)."""

from __future__ import annotations

from dataclasses import dataclass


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
        if self.fps < 0 or self.width <= 0 or self.height <= 0:
            raise ValueError("fps must be >= 0 and width, height > 0")
        if len(self.fourcc) != 4:
            raise ValueError(f"fourcc must be 4 characters, got {self.fourcc!r}")
        if not 1 <= self.jpeg_quality <= 100:
            raise ValueError(f"jpeg_quality must be 1..100, got {self.jpeg_quality}")
        if self.read_timeout <= 0:
            raise ValueError("read_timeout must be > 0")
