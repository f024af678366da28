"""camera_node from video files and image folders, in its own process; the paced sources."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import CompressedImage, Image

from audio_vla_core.camera.config import CameraConfig
from audio_vla_core.camera.sources import ImageFolderSource, VideoFileSource, open_source
from audio_vla_core.errors import ConfigError
from audio_vla_core.ros import qos
from audio_vla_core.ros.conversions import msg_to_image
from audio_vla_core.signals import pattern_image
from support.processes import wait_for

NODE = str(Path(sys.executable).parent / "camera_node")


def write_video(path: Path, frames: int, fps: float = 30.0, size=(480, 640)) -> list[np.ndarray]:
    """Write an MJPG video; return its frames as OpenCV decodes them (RGB)."""
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, size[::-1])
    for i in range(frames):
        writer.write(cv2.cvtColor(pattern_image(i * 37, *size), cv2.COLOR_RGB2BGR))
    writer.release()
    capture = cv2.VideoCapture(str(path))
    decoded = []
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        decoded.append(cv2.cvtColor(frame, cv2.COLOR_BGR2RGB))
    assert len(decoded) == frames
    return decoded


def start_camera(spawn, source: Path, *params: str, namespace: str = "/cameras/wrist"):
    args = [a for p in params for a in ("-p", p)]
    return spawn(
        [NODE, "--ros-args", "-r", f"__ns:={namespace}", "-p", f"source:={source}", *args],
        name="camera",
    )


def test_video_file_is_published_at_30_fps_frame_for_frame(spawn, probe, tmp_path):
    video = tmp_path / "wrist.avi"
    index = {frame.tobytes(): i for i, frame in enumerate(write_video(video, 90))}
    # Best effort like the node, with room to spare: on a loaded machine this process may not
    # be scheduled for a few frame periods.
    deep = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
    images = probe.subscribe(Image, "/cameras/wrist/image_raw", deep, raw=True)
    jpegs = probe.subscribe(CompressedImage, "/cameras/wrist/image_raw/compressed", deep, raw=True)
    diagnostics = probe.subscribe(DiagnosticArray, "/diagnostics", qos.DIAGNOSTICS)
    node = start_camera(spawn, video, "loop:=true")
    # Frames published before discovery matched this subscriber are not counted.
    wait_for(lambda: len(images) >= 1, 20, "the first frame", on_fail=node.output)
    time.sleep(4.0)
    msgs = [deserialize_message(data, Image) for data in list(images.messages)]
    assert (msgs[0].height, msgs[0].width, msgs[0].encoding) == (480, 640, "rgb8")
    # A KeyError here is a frame that is not in the file.
    positions = [index[msg_to_image(m).tobytes()] for m in msgs]
    steps = np.diff(positions) % 90
    reports = len(diagnostics)
    wait_for(lambda: len(diagnostics) > reports, 5, "a camera report after the frames")
    dropped = int(next(kv.value for kv in diagnostics.messages[-1].status[0].values
                       if kv.key == "dropped"))
    # In file order, never repeated. A source that fell behind (a busy machine) skips to stay
    # on its 30 fps schedule, as a camera would: every skipped frame is one it counted, and
    # they are few (seen: 8 in one stall at start-up).
    skipped = int(np.sum(steps - 1))
    assert np.all(steps >= 1) and skipped <= min(dropped, len(msgs) // 10), \
        f"frames skipped or repeated: steps {sorted(set(steps.tolist()))}, node dropped {dropped}"
    assert len(msgs) >= 115  # 4 s, looping through the 3 s file
    # The file's own pace: its frame index against the publish stamps, fitted over the whole
    # run, so one late frame (before a skip) or a late arrival here cannot skew it.
    stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in msgs]
    pace = np.polyfit(stamps, np.concatenate([[0], np.cumsum(steps)]), 1)[0]
    assert pace == pytest.approx(30.0, abs=0.5)
    jpeg = deserialize_message(jpegs.messages[-1], CompressedImage)
    assert jpeg.format == "jpeg"
    decoded_jpeg = cv2.imdecode(np.frombuffer(jpeg.data, np.uint8), cv2.IMREAD_COLOR)
    assert decoded_jpeg.shape == (480, 640, 3)


def test_image_folder_loops_in_order_and_is_resized(spawn, probe, tmp_path):
    folder = tmp_path / "frames"
    folder.mkdir()
    originals = [pattern_image(i, 240, 320) for i in range(4)]
    for i, image in enumerate(originals):
        cv2.imwrite(str(folder / f"{i:03d}.png"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    expected = [cv2.resize(im, (640, 480), interpolation=cv2.INTER_AREA) for im in originals]
    images = probe.subscribe(Image, "/cameras/third_person/image_raw")
    node = start_camera(
        spawn,
        folder,
        "fps:=20.0",
        "loop:=true",
        "publish_compressed:=false",
        namespace="/cameras/third_person",
    )
    wait_for(lambda: len(images) >= 12, 20, "12 frames", on_fail=node.output)
    frames = [msg_to_image(m) for m in list(images.messages)[:12]]
    first = next(i for i, e in enumerate(expected) if np.array_equal(e, frames[0]))
    for k, frame in enumerate(frames):
        np.testing.assert_array_equal(frame, expected[(first + k) % 4])


def test_bad_source_is_one_line(spawn, tmp_path):
    node = start_camera(spawn, tmp_path / "missing.mp4")
    assert node.wait(timeout=20) == 2
    out = node.output()
    assert "is not a device, a video file or a folder" in out and "Traceback" not in out


def test_paced_file_skips_and_counts_frames_when_the_reader_is_late(tmp_path):
    video = tmp_path / "v.avi"
    decoded = write_video(video, 30, size=(48, 64))
    config = CameraConfig(source=str(video), fps=30.0, width=64, height=48)
    with VideoFileSource(config) as source:
        first = source.read()
        time.sleep(0.2)  # six frame periods late
        late = source.read()
    np.testing.assert_array_equal(first, decoded[0])
    skipped = next(i for i, d in enumerate(decoded) if np.array_equal(d, late))
    assert skipped == 1 + source.dropped
    assert 5 <= source.dropped <= 7


def test_folder_without_images_and_kind_selection(tmp_path):
    (tmp_path / "notes.txt").write_text("x")
    with pytest.raises(ConfigError, match="holds no images"):
        open_source(CameraConfig(source=str(tmp_path)))
    assert isinstance(ImageFolderSource(CameraConfig(source=str(tmp_path))), ImageFolderSource)
    with pytest.raises(ValueError, match="jpeg_quality must be 1..100"):
        CameraConfig(jpeg_quality=0)
