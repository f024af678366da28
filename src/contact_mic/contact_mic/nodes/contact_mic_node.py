"""contact_mic_node: piezo contact microphones -> AudioChunk, one chunk per 25 Hz step.

The PortAudio callback only copies each block into a queue; a pump thread stamps nothing and
publishes at once, and watches for a device that stops delivering (unplugged, server gone),
which it reopens with back-off while `/diagnostics` says so. The executor thread only reports.
"""

from __future__ import annotations

import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.time import Time

from audio_vla_core.errors import AudioVlaError
from audio_vla_core.ros import diagnostics, qos
from audio_vla_core.ros.conversions import audio_to_msg
from audio_vla_core.ros.params import declare_config
from audio_vla_core.ros.runtime import node_main
from audio_vla_msgs.msg import AudioChunk
from contact_mic.config import ContactMicConfig
from contact_mic.sources import AudioSource, CapturedBlock, DeviceSource, FileSource
from contact_mic.stats import CaptureStats

_READ_TIMEOUT_S = 0.05


class ContactMicNode(Node):
    def __init__(self) -> None:
        super().__init__("contact_mic")
        self.config = c = declare_config(self, ContactMicConfig)
        self._source: AudioSource = FileSource(c) if c.file else DeviceSource(c)
        self._source.open()
        self._pub = self.create_publisher(AudioChunk, c.topic, qos.AUDIO)
        self._diag = self.create_publisher(DiagnosticArray, "/diagnostics", qos.DIAGNOSTICS)
        self._stats = CaptureStats(c.channels)
        self._state = "capturing"
        self._error = ""
        self._stop = threading.Event()
        self._last_report = time.monotonic()
        self._reported_gaps = "0"
        self._reported_thread = ""
        self._pump_thread = threading.Thread(target=self._pump, name="audio-pump", daemon=True)
        self._pump_thread.start()
        self.create_timer(c.diagnostics_period, self._report)
        self.get_logger().info(
            f"publishing {c.channels} ch at {c.sample_rate} Hz in {c.block_frames}-frame chunks "
            f"from {self._source.description} on '{self._pub.topic_name}'"
        )

    def _pump(self) -> None:
        last_block = time.monotonic()
        backoff = 0.5
        while not self._stop.is_set():
            block = self._source.read(_READ_TIMEOUT_S)
            now = time.monotonic()
            if block is not None:
                self._publish(block)
                last_block = now
                continue
            if isinstance(self._source, FileSource) and self._source.finished:
                if self._state != "finished":
                    self._state = "finished"
                    self.get_logger().info(f"end of {self._source.description}")
                continue
            if (
                isinstance(self._source, DeviceSource)
                and now - last_block > self.config.stall_timeout
            ):
                self._state = "reopening"
                self.get_logger().warn(
                    f"no audio from {self._source.description} for {now - last_block:.1f} s; "
                    "reopening"
                )
                try:
                    self._source.reopen()
                except AudioVlaError as e:
                    self._error = str(e)
                    self.get_logger().error(f"reopen failed: {e}; retrying in {backoff:.1f} s")
                    self._stop.wait(backoff)
                    backoff = min(2 * backoff, self.config.reopen_backoff_max)
                    continue
                self.get_logger().info(f"reopened {self._source.description}")
                self._state, self._error, backoff = "capturing", "", 0.5
                last_block = time.monotonic()

    def _publish(self, block: CapturedBlock) -> None:
        if block.lost_frames:
            self.get_logger().warn(
                f"{block.lost_frames} frames lost before frame {block.first_frame}"
            )
        self._stats.add(block)
        self._pub.publish(
            audio_to_msg(
                block.data,
                first_frame=block.first_frame,
                sample_rate=self.config.sample_rate,
                stamp=Time(nanoseconds=block.stamp_ns).to_msg(),
                frame_id=self.config.frame_id,
            )
        )

    def _report(self) -> None:
        now = time.monotonic()
        values = self._stats.period(now - self._last_report)
        self._last_report = now
        if isinstance(self._source, DeviceSource):
            values["overflows"] = str(self._source.overflows)
            values["gaps_unflagged"] = str(self._source.unflagged_gaps)
            values["capture_thread"] = self._source.capture_thread
            self._check_capture_thread(self._source.capture_thread)
        values["state"] = self._state
        level = {"capturing": diagnostics.OK, "finished": diagnostics.OK}.get(
            self._state, diagnostics.ERROR
        )
        if level == diagnostics.OK and values["gaps"] != self._reported_gaps:
            level = diagnostics.WARN  # frames were lost in this period
        self._reported_gaps = values["gaps"]
        name = f"{self.get_name()}: {self._source.description}"
        message = self._error or self._state
        self._diag.publish(
            diagnostics.array(
                self, diagnostics.status(level, name, message, values, self._source.description)
            )
        )

    def _check_capture_thread(self, scheduling: str) -> None:
        if not scheduling or scheduling == self._reported_thread:
            return
        self._reported_thread = scheduling
        wanted = self.config.realtime_priority
        policy, _, priority = scheduling.partition(" ")
        if wanted and not (policy in ("SCHED_FIFO", "SCHED_RR") and int(priority) >= wanted):
            self.get_logger().warn(
                f"the capture thread runs {scheduling}, not SCHED_FIFO {wanted}: busier real-time "
                "threads (the Piper driver's run at 50) can make it miss periods and lose audio; "
                "grant CAP_SYS_NICE or an rtprio limit (e.g. @audio - rtprio 95)"
            )
        else:
            self.get_logger().info(f"capture thread: {scheduling}")

    def destroy_node(self) -> None:
        self._stop.set()
        self._pump_thread.join(timeout=2.0)
        self._source.close()
        super().destroy_node()


main = node_main(ContactMicNode)
