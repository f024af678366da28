"""200 Hz JointState publisher for bench_recorder.py (a stand-in for the driver's rate)."""

from __future__ import annotations

import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState

from audio_vla_core.ros.runtime import node_main


class JointPublisher(Node):
    def __init__(self) -> None:
        super().__init__("joint_publisher")
        self._pub = self.create_publisher(JointState, "/piper/joint_states", 50)
        self._names = [f"joint{i}" for i in range(1, 7)] + ["gripper"]
        self._k = 0
        self.create_timer(0.005, self._tick)

    def _tick(self) -> None:
        msg = JointState(name=self._names, position=[self._k * 1e-3] * 7)
        msg.header.stamp = self.get_clock().now().to_msg()
        self._pub.publish(msg)
        self._k += 1


if __name__ == "__main__":
    rclpy.logging.get_logger("joint_publisher")
    node_main(JointPublisher)()
