"""scale_node: a food scale on a serial port -> ScaleReading on ``~/reading`` (/scale/reading).

The serial port is read on a thread of its own (``tcr.scale.ScaleReader``), so a scale that
stalls or vanishes never holds up the executor; it is reopened with back-off while
``/diagnostics`` says so. ``~/tare`` (std_srvs/Trigger) zeroes the readings on the current
settled weight (a software tare: the scale's display is unchanged).
"""

from __future__ import annotations

import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.time import Time
from std_srvs.srv import Trigger

from audio_vla_core.ros import diagnostics, qos
from audio_vla_core.ros.params import declare_config
from audio_vla_core.ros.runtime import node_main
from audio_vla_core.tcr.scale import ScaleConfig, ScaleError, ScaleReader, ScaleSample
from audio_vla_msgs.msg import ScaleReading

# Reliable: tcr_node scores from these and the recorder must not lose them (~5 s at 10 Hz).
READINGS = QoSProfile(
    depth=50, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE
)


class ScaleNode(Node):
    def __init__(self) -> None:
        super().__init__("scale")
        self.config = c = declare_config(self, ScaleConfig)
        self._reader = ScaleReader(c, self._publish, logger=self.get_logger())
        self._reader.open()  # a missing port is one error line at start, exit code 2
        self._pub = self.create_publisher(ScaleReading, "~/reading", READINGS)
        self._diag = self.create_publisher(DiagnosticArray, "/diagnostics", qos.DIAGNOSTICS)
        self.create_service(Trigger, "~/tare", self._tare)
        self._last: ScaleSample | None = None
        self._last_stamp = Time(clock_type=self.get_clock().clock_type)
        self._period_readings = 0
        self._reported_rejected = 0
        self._last_report = time.monotonic()
        self._stop = threading.Event()
        self._thread = threading.Thread(
            target=self._reader.run, args=(self._stop,), name="scale-reader", daemon=True
        )
        self._thread.start()
        self.create_timer(c.diagnostics_period, self._report)
        self.get_logger().info(
            f"reading {self._reader.description}, publishing on '{self._pub.topic_name}'"
        )

    def _publish(self, sample: ScaleSample) -> None:
        msg = ScaleReading(grams=sample.grams, stable=sample.stable, raw_unit=sample.unit)
        age = Duration(nanoseconds=int((time.monotonic() - sample.time) * 1e9))
        # Two clock reads per sample: a preemption between them must not send stamps backwards.
        stamp = max(self.get_clock().now() - age, self._last_stamp)
        self._last_stamp = stamp
        msg.header.stamp = stamp.to_msg()
        msg.header.frame_id = self.config.frame_id
        self._pub.publish(msg)
        self._last = sample
        self._period_readings += 1

    def _tare(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        try:
            tare = self._reader.tare()
        except ScaleError as e:
            response.success, response.message = False, str(e)
            return response
        response.success = True
        response.message = f"tare {tare:.3f} g: readings are now relative to it"
        self.get_logger().info(response.message)
        return response

    def _report(self) -> None:
        now = time.monotonic()
        rate = self._period_readings / max(now - self._last_report, 1e-3)
        self._period_readings, self._last_report = 0, now
        counters = self._reader.counters
        values = {
            "state": self._reader.state,
            "rate_hz": f"{rate:.2f}",
            "lines": str(counters.lines),
            "readings": str(counters.readings),
            "rejected": str(counters.rejected),
            "rejected_by_reason": ", ".join(f"{r}: {n}" for r, n in counters.reasons.items()),
            "last_rejection": counters.last_rejection,
            "disconnects": str(counters.disconnects),
            "reconnects": str(counters.reconnects),
            "last_loss": counters.last_loss,
            "tare_grams": f"{self._reader.tare_grams:.3f}",
        }
        if self._last is not None:
            values["grams"] = f"{self._last.grams:.3f}"
            values["stable"] = str(self._last.stable).lower()
        if self._reader.state != "reading":
            level, message = diagnostics.ERROR, self._reader.error or self._reader.state
        elif counters.rejected != self._reported_rejected:
            level, message = diagnostics.WARN, f"rejected lines: {counters.last_rejection}"
        elif rate == 0:
            level, message = diagnostics.WARN, "no readings"
        else:
            level, message = diagnostics.OK, "reading"
        self._reported_rejected = counters.rejected
        name = f"{self.get_fully_qualified_name()}: {self.config.port}"
        self._diag.publish(
            diagnostics.array(self, diagnostics.status(level, name, message, values,
                                                       self.config.port))
        )

    def destroy_node(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self._reader.close()
        super().destroy_node()


main = node_main(ScaleNode)
