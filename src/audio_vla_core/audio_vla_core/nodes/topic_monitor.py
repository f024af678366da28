"""topic_monitor_node: rates, gaps and bandwidth of a list of topics, whatever their type.

Subscribes in serialized form (no deserialisation), learns each topic's type from the graph,
reports on `/diagnostics` (WARN when a topic runs below its expected rate) and writes a JSON
summary, so launch profiles and tests can check that every stream is flowing.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data

from audio_vla_core import validation
from audio_vla_core.ros import diagnostics, qos
from audio_vla_core.ros.message_types import message_class
from audio_vla_core.ros.params import declare_config
from audio_vla_core.ros.runtime import node_main
from audio_vla_core.topic_stats import TopicStats

_MAX_EXPECTED_RATE_HZ = 1e6  # above any topic's real rate; keeps inf and NaN out


@dataclass(frozen=True)
class TopicMonitorConfig:
    topics: tuple[str, ...] = ()
    # Same length as `topics` (0 = no expectation), or empty.
    expected_rates: tuple[float, ...] = ()
    # A topic below this fraction of its expected rate is reported as WARN.
    rate_tolerance: float = 0.9
    report_period: float = 1.0
    summary_path: str = ""

    def __post_init__(self) -> None:
        if not self.topics:
            raise ValueError("parameter 'topics' lists no topic to monitor")
        validation.check_topics("topics", self.topics)
        validation.check_names("topics", self.topics)
        if self.expected_rates and len(self.expected_rates) != len(self.topics):
            raise ValueError(
                f"'expected_rates' has {len(self.expected_rates)} entries for "
                f"{len(self.topics)} topics"
            )
        for i, rate in enumerate(self.expected_rates):
            validation.check_range(f"expected_rates[{i}]", rate, 0, _MAX_EXPECTED_RATE_HZ)
        validation.check_positive("rate_tolerance", self.rate_tolerance, 1)
        validation.check_period("report_period", self.report_period)


class TopicMonitorNode(Node):
    def __init__(self) -> None:
        super().__init__("topic_monitor")
        self.config = declare_config(self, TopicMonitorConfig)
        c = self.config
        self._names = [self.resolve_topic_name(t) for t in c.topics]
        rates = c.expected_rates or (0.0,) * len(self._names)
        self._expected = dict(zip(self._names, rates, strict=True))
        self._stats = {name: TopicStats() for name in self._names}
        self._types: dict[str, str] = {}
        self._start = time.monotonic()
        self._all_seen_after: float | None = None
        self._diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", qos.DIAGNOSTICS)
        self.create_timer(0.2, self._discover)
        self.create_timer(c.report_period, self._report)

    def _discover(self) -> None:
        for name, types in self.get_topic_names_and_types():
            if name in self._stats and name not in self._types and types:
                self._types[name] = types[0]
                self.create_subscription(
                    message_class(types[0]),
                    name,
                    lambda data, n=name: self._on_message(n, data),
                    qos_profile_sensor_data,
                    raw=True,
                )
                self.get_logger().info(f"monitoring {name} [{types[0]}]")

    def _on_message(self, name: str, data: bytes) -> None:
        now = time.monotonic()
        self._stats[name].add(now - self._start, len(data))
        if self._all_seen_after is None and all(s.count for s in self._stats.values()):
            self._all_seen_after = now - self._start
            self.get_logger().info(
                f"all {len(self._stats)} topics publishing {self._all_seen_after:.2f} s after start"
            )

    def _report(self) -> None:
        now = time.monotonic() - self._start
        statuses = []
        for name, stats in self._stats.items():
            rate = stats.recent_rate(now)
            expected = self._expected[name]
            ok = stats.count > 0 and (not expected or rate >= expected * self.config.rate_tolerance)
            message = "ok" if ok else ("no messages" if not stats.count else "rate low")
            values = {**stats.summary(now), "expected_rate_hz": expected}
            statuses.append(
                diagnostics.status(
                    diagnostics.OK if ok else diagnostics.WARN,
                    f"topic_monitor: {name}",
                    message,
                    values,
                )
            )
        self._diag_pub.publish(diagnostics.array(self, *statuses))
        self._write_summary(now)

    def _write_summary(self, now: float) -> None:
        if not self.config.summary_path:
            return
        summary = {
            "all_seen_after_s": self._all_seen_after,
            "topics": {
                n: {
                    "type": self._types.get(n),
                    "expected_rate_hz": self._expected[n],
                    **s.summary(now),
                }
                for n, s in self._stats.items()
            },
        }
        path = Path(self.config.summary_path)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(summary, indent=2))
        tmp.replace(path)

    def destroy_node(self) -> None:
        now = time.monotonic() - self._start
        self._write_summary(now)
        for name, stats in self._stats.items():
            self.get_logger().info(
                f"{name}: {stats.count} msgs, {stats.mean_rate():.2f} Hz, "
                f"{stats.mean_bandwidth() / 1e6:.2f} MB/s, "
                f"longest gap {stats.max_gap_s * 1e3:.1f} ms"
            )
        super().destroy_node()


main = node_main(TopicMonitorNode)
