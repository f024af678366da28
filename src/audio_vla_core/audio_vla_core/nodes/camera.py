"""camera_node: a camera, video file or image folder -> `image_raw` (rgb8) and
`image_raw/compressed` (JPEG), placed by the node's namespace (/cameras/third_person, ...).

Frames are read and published from a thread of their own, so a slow or stalled camera never
holds up the executor or any other node; stalls are counted as read timeouts, and a device that
stalls is reopened.
"""

from __future__ import annotations

import threading
import time

import cv2
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from sensor_msgs.msg import CompressedImage, Image

from audio_vla_core.camera.config import CameraConfig
from audio_vla_core.camera.sources import DeviceSource, FrameSource, open_source
from audio_vla_core.errors import AudioVlaError
from audio_vla_core.ros import diagnostics, qos
from audio_vla_core.ros.conversions import image_to_msg
from audio_vla_core.ros.params import declare_config
from audio_vla_core.ros.runtime import node_main


class CameraNode(Node):
    def __init__(self) -> None:
        super().__init__("camera")
        self.config = c = declare_config(self, CameraConfig)
        self._source: FrameSource = open_source(c)
        self._image_pub = self.create_publisher(Image, "image_raw", qos.IMAGE)
        self._jpeg_pub = (
            self.create_publisher(CompressedImage, "image_raw/compressed", qos.IMAGE)
            if c.publish_compressed
            else None
        )
        self._diag = self.create_publisher(DiagnosticArray, "/diagnostics", qos.DIAGNOSTICS)
        self._frames = 0
        self._period_frames = 0
        self._timeouts = 0
        self._last_frame = time.monotonic()
        self._last_report = time.monotonic()
        self._error = ""
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._pump, name="camera-pump", daemon=True)
        self._thread.start()
        self.create_timer(c.diagnostics_period, self._report)
        granted = f" ({self._source.granted})" if isinstance(self._source, DeviceSource) else ""
        self.get_logger().info(
            f"publishing {self._source.description}{granted} as {c.width}x{c.height} rgb8 on "
            f"'{self._image_pub.topic_name}'" + (" + JPEG" if self._jpeg_pub else "")
        )

    def _pump(self) -> None:
        stalled = finished_logged = False
        while not self._stop.is_set():
            try:
                rgb = self._source.read()
            except AudioVlaError as e:
                self._error = str(e)
                self.get_logger().error(str(e))
                self._stop.wait(self.config.read_timeout)
                continue
            now = time.monotonic()
            if rgb is not None:
                self._publish(rgb)
                self._last_frame, stalled, self._error = now, False, ""
                continue
            if self._source.finished:
                if not finished_logged:
                    finished_logged = True
                    self.get_logger().info(
                        f"end of {self._source.description} after {self._frames} frames"
                    )
                self._stop.wait(0.1)
                continue
            if now - self._last_frame > self.config.read_timeout and not stalled:
                stalled = True
                self._timeouts += 1
                self._error = f"no frame for {now - self._last_frame:.1f} s"
                self.get_logger().warn(f"{self._source.description}: {self._error}; reopening")
                self._reopen()

    def _reopen(self) -> None:
        self._source.close()
        try:
            self._source.open()
        except AudioVlaError as e:
            self._error = str(e)
            self.get_logger().error(f"reopen failed: {e}")
            self._stop.wait(self.config.read_timeout)

    def _publish(self, rgb) -> None:
        stamp = self.get_clock().now().to_msg()
        self._image_pub.publish(image_to_msg(rgb, stamp, self.config.frame_id))
        if self._jpeg_pub is not None:
            ok, jpeg = cv2.imencode(
                ".jpg",
                cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR),
                [cv2.IMWRITE_JPEG_QUALITY, self.config.jpeg_quality],
            )
            if ok:
                msg = CompressedImage(format="jpeg", data=jpeg.tobytes())
                msg.header.stamp, msg.header.frame_id = stamp, self.config.frame_id
                self._jpeg_pub.publish(msg)
        self._frames += 1
        self._period_frames += 1

    def _report(self) -> None:
        now = time.monotonic()
        rate = self._period_frames / (now - self._last_report)
        self._period_frames, self._last_report = 0, now
        if self._source.finished:
            level, message = diagnostics.OK, "end of file"
        elif self._error:
            level, message = diagnostics.ERROR, self._error
        elif self.config.fps and rate < 0.9 * self.config.fps:
            level, message = diagnostics.WARN, "rate low"
        else:
            level, message = diagnostics.OK, "ok"
        values = {
            "rate_hz": f"{rate:.2f}",
            "frames": str(self._frames),
            "dropped": str(self._source.dropped),
            "rejected": str(self._source.rejected),
            "read_timeouts": str(self._timeouts),
        }
        name = f"{self.get_fully_qualified_name()}: {self._source.description}"
        self._diag.publish(
            diagnostics.array(
                self, diagnostics.status(level, name, message, values, self.config.source)
            )
        )

    def destroy_node(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self._source.close()
        super().destroy_node()


main = node_main(CameraNode)
