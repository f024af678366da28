"""Camera sources given bad input: refused at open with a ConfigError, or a counted rejection."""

from __future__ import annotations

import logging
import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from audio_vla_core.camera.config import CameraConfig
from audio_vla_core.camera.sources import DeviceSource, ImageFolderSource, open_source
from audio_vla_core.errors import ConfigError

SIZE = dict(width=8, height=6)


class FakeCapture:
    """Stands in for cv2.VideoCapture: hands out the given frames, then reports the end."""

    def __init__(self, frames: list, fps: float = 30.0) -> None:
        self.frames = list(frames)
        self.fps = fps

    def isOpened(self) -> bool:  # noqa: N802 - OpenCV's name
        return True

    def set(self, prop: int, value: float) -> bool:
        return True

    def get(self, prop: int) -> float:
        return self.fps if prop == cv2.CAP_PROP_FPS else 0.0

    def read(self) -> tuple[bool, np.ndarray | None]:
        return (True, self.frames.pop(0)) if self.frames else (False, None)

    def release(self) -> None:
        pass


@pytest.fixture
def fake_capture(monkeypatch: pytest.MonkeyPatch):
    def install(frames: list, fps: float = 30.0) -> FakeCapture:
        capture = FakeCapture(frames, fps)
        monkeypatch.setattr(cv2, "VideoCapture", lambda *args: capture)
        return capture

    return install


def test_device_frames_that_are_no_image_are_counted_and_reading_goes_on(fake_capture, caplog):
    bgr = np.zeros((6, 8, 3), np.uint8)
    bgr[..., 0] = 255  # blue
    fake_capture([
        None,  # the driver said ok but gave nothing
        np.zeros((6, 8, 3), np.uint16),
        np.zeros((6, 8, 2), np.uint8),
        np.zeros((0, 8, 3), np.uint8),
        np.full((6, 8), 7, np.uint8),  # gray
        np.full((12, 16, 4), 9, np.uint8),  # BGRA at another size
        bgr,
    ])
    with caplog.at_level(logging.WARNING), DeviceSource(CameraConfig(source="0", **SIZE)) as cam:
        frames = [cam.read() for _ in range(7)]
    assert frames[:4] == [None] * 4 and cam.rejected == 4
    assert all(f.shape == (6, 8, 3) and f.dtype == np.uint8 for f in frames[4:])
    assert np.all(frames[4] == 7) and np.all(frames[5] == 9)
    assert np.all(frames[6][..., 2] == 255) and np.all(frames[6][..., 0] == 0)  # RGB order
    rejections = [r.getMessage() for r in caplog.records]
    assert rejections == [
        "camera 0: frame rejected: no image data",
        "camera 0: frame rejected: uint16 pixels, not 8-bit",
        "camera 0: frame rejected: shape (6, 8, 2), not height x width x 1, 3 or 4 channels",
    ]  # the empty frame is "no image data" again: each kind is logged once


def test_an_image_that_does_not_decode_is_skipped_and_counted(tmp_path, caplog):
    for i in range(3):
        cv2.imwrite(str(tmp_path / f"{i}.png"), np.full((6, 8, 3), 40 * i, np.uint8))
    (tmp_path / "1.png").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(40))  # damaged
    config = CameraConfig(source=str(tmp_path), fps=20.0, **SIZE)  # slow: nothing is skipped
    with caplog.at_level(logging.WARNING), ImageFolderSource(config) as folder:
        frames = [folder.read() for _ in range(3)]
        assert folder.read() is None and folder.finished
    assert frames[1] is None and folder.rejected == 1
    assert np.all(frames[0] == 0) and np.all(frames[2] == 80)
    assert "frame rejected: cannot decode image 1.png" in caplog.text


@pytest.mark.parametrize("fps", [math.nan, -1.0, 0.0, math.inf])
def test_a_video_that_names_no_frame_rate_plays_at_30_fps_with_a_warning(
        fake_capture, tmp_path, caplog, fps):
    video = tmp_path / "v.avi"
    video.write_bytes(b"stands in")
    fake_capture([np.zeros((6, 8, 3), np.uint8)], fps=fps)
    with caplog.at_level(logging.WARNING):
        source = open_source(CameraConfig(source=str(video), fps=0.0, **SIZE))
    assert source.rate == 30.0
    assert "names no frame rate" in caplog.text and "set the 'fps' parameter" in caplog.text
    assert source.read().shape == (6, 8, 3)


def test_a_truncated_video_plays_what_it_holds_and_ends(tmp_path):
    video = tmp_path / "v.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (64, 48))
    rng = np.random.default_rng(0)
    for _ in range(20):  # noise: frames large beside the header, which stays whole
        writer.write(rng.integers(0, 255, (48, 64, 3), dtype=np.uint8))
    writer.release()
    video.write_bytes(video.read_bytes()[: video.stat().st_size // 2])
    with open_source(CameraConfig(source=str(video), fps=200.0, **SIZE)) as source:
        frames = [source.read() for _ in range(25)]
    assert source.finished
    played = [f for f in frames if f is not None]
    assert 0 < len(played) + source.dropped < 20 and all(f.shape == (6, 8, 3) for f in played)


@pytest.mark.parametrize(("source", "message"), [
    ("²", "camera source '²' is not a device, a video file or a folder"),  # str.isdigit() is True
    ("9" * 5000, r"camera index 9{20} is out of range \(0\.\.2147483647\)"),
    ("99999999999", r"camera index 99999999999 is out of range"),
])
def test_impossible_device_indices_are_config_errors(tmp_path, monkeypatch, source, message):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match=message):
        open_source(CameraConfig(source=source))


def test_a_file_that_is_no_video_is_a_config_error(tmp_path: Path):
    garbage = tmp_path / "v.mp4"
    garbage.write_bytes(bytes(range(256)) * 8)
    with pytest.raises(ConfigError, match=f"cannot decode video file {garbage}"):
        open_source(CameraConfig(source=str(garbage)))
