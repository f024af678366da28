"""run_summary_node: what a closed-loop run achieved, printed when the run ends.

Listens to the action chunks, /diagnostics and the TCR scores (``audio_vla_core.run_summary``)
and, on shutdown, logs a summary and writes it as JSON to ``summary_path`` (if set), so
`make demo` and unattended runs end with chunk counts, the executed action rate, latencies,
observation age and TCR.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from trajectory_msgs.msg import JointTrajectory

from audio_vla_core import validation
from audio_vla_core.ros import qos
from audio_vla_core.ros.params import declare_config
from audio_vla_core.ros.runtime import node_main
from audio_vla_core.run_summary import RunSummary
from audio_vla_msgs.msg import TcrScore

NS = 1e-9


@dataclass(frozen=True)
class RunSummaryConfig:
    chunk_topic: str = "/policy/action_chunk"
    tcr_topic: str = "/tcr/score"  # final scores; live ones on <tcr_topic>/live
    summary_path: str = ""

    def __post_init__(self) -> None:
        validation.check_topic("chunk_topic", self.chunk_topic)
        validation.check_topic("tcr_topic", self.tcr_topic)


def _seconds(stamp) -> float:
    return stamp.sec + stamp.nanosec * NS


class RunSummaryNode(Node):
    def __init__(self) -> None:
        super().__init__("run_summary")
        self.config = c = declare_config(self, RunSummaryConfig)
        self.summary = RunSummary()
        self.create_subscription(JointTrajectory, c.chunk_topic, self._on_chunk, 10)
        self.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics,
                                 qos.DIAGNOSTICS)
        self.create_subscription(TcrScore, c.tcr_topic, lambda m: self._on_tcr(m, True),
                                 qos.TCR_FINAL)
        self.create_subscription(TcrScore, c.tcr_topic + "/live",
                                 lambda m: self._on_tcr(m, False), qos.TCR_LIVE)

    def _on_chunk(self, msg: JointTrajectory) -> None:
        now = self.get_clock().now().nanoseconds * NS
        horizon = _seconds(msg.points[-1].time_from_start) if msg.points else 0.0
        self.summary.add_chunk(now, _seconds(msg.header.stamp), horizon)

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        stamp = _seconds(msg.header.stamp)
        for status in msg.status:
            self.summary.add_status(status.name, stamp, status.message,
                                    {kv.key: kv.value for kv in status.values},
                                    status.hardware_id)

    def _on_tcr(self, msg: TcrScore, final: bool) -> None:
        if final or not (self.summary.tcr or {}).get("final"):
            self.summary.add_tcr(msg.task, msg.tcr, msg.progress, msg.target, final)

    def destroy_node(self) -> None:
        logger = self.get_logger()
        logger.info("run summary:")
        for line in self.summary.lines():
            logger.info("  " + line)
        if self.config.summary_path:
            path = Path(self.config.summary_path)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(self.summary.as_dict(), indent=2))
            logger.info(f"summary written to {path}")
        super().destroy_node()


main = node_main(RunSummaryNode)
