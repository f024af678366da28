"""piper_driver_node: the Piper on ROS 2 (joint states, diagnostics, commands, chunk executor).

Publishes /piper/joint_states at the arm's feedback rate (straight from the CAN receive thread)
and /teleop/leader_joint_states while a leader arm is active; executes /policy/action_chunk and
/piper/joint_command in "control" mode; /piper/enable, /piper/disable, /piper/estop and
/piper/resume are std_srvs/Trigger services. Bus faults never stop the node: it reports them on
/diagnostics and reconnects.
"""
from __future__ import annotations

import logging
from collections.abc import Callable

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from audio_vla_core.ros.params import declare_config
from audio_vla_core.ros.runtime import node_main
from piper_driver.arm import PiperArm
from piper_driver.assembly import JointSample
from piper_driver.chunk_executor import ChunkExecutor
from piper_driver.config import DriverConfig
from piper_driver.control_loop import ControlLoop
from piper_driver.diagnostics import DiagnosticsReporter
from piper_driver.errors import CommandRejected
from piper_driver.nodes.messages import diagnostic_array, joint_state, trajectory_parts
from piper_driver.nodes.ros_logging import forward_logs
from piper_driver.realtime import use_realtime_priority
from piper_driver.stats import ThrottledLog

# Reliable so a recorder can subscribe reliably; shallow so a slow reader never backs up the bus.
STATE_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
COMMAND_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
ACTIONS = ("enable", "disable", "estop", "resume")
OBSERVER_ACTIONS = ("estop",)  # an e-stop is never refused

log = logging.getLogger(__name__)


class PiperDriverNode(Node):
    def __init__(self) -> None:
        super().__init__("piper_driver")
        self.config = c = declare_config(self, DriverConfig)
        self._log_handler = forward_logs(self, "piper_driver")
        # This (executor) thread takes the GIL too: if an ordinary process could preempt it while
        # it holds it, the real-time control and receive threads would wait behind it.
        use_realtime_priority(max(c.realtime_priority - 2, 1) if c.realtime_priority else 0,
                              "ROS executor")
        self._rejections = ThrottledLog(log)
        self._observer = c.mode == "observer"
        self._state_pub = self.create_publisher(JointState, "/piper/joint_states", STATE_QOS)
        self._leader_pub = self.create_publisher(JointState, "/teleop/leader_joint_states",
                                                 STATE_QOS)
        self._diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.arm = PiperArm(c.bus_config(), on_state=self._publish_state,
                            on_leader=self._publish_leader)
        self.loop = ControlLoop(self.arm, ChunkExecutor(c.executor_config()),
                                speed_percent=c.speed_percent, gripper_effort=c.gripper_effort_nm,
                                realtime_priority=c.realtime_priority)
        self._reporter = DiagnosticsReporter(self.arm, self.loop, c.stale_feedback_s)
        self.create_subscription(JointTrajectory, "/policy/action_chunk", self._on_chunk,
                                 COMMAND_QOS)
        self.create_subscription(JointState, "/piper/joint_command", self._on_command,
                                 COMMAND_QOS)
        for action in ACTIONS:
            self.create_service(Trigger, f"/piper/{action}", self._service(action))
        self.create_timer(c.diagnostics_period_s, self._publish_diagnostics)
        self.arm.start()
        if not self._observer:
            self.loop.start()
        if c.enable_on_start:  # the config allows it in control mode only
            self._enable_timer = self.create_timer(0.1, self._enable_when_connected)
        self.get_logger().info(f"{c.mode} mode on {c.interface} {c.channel}")

    def _enable_when_connected(self) -> None:
        if self.arm.latest is None:
            return
        self._enable_timer.cancel()
        ok, message = self.loop.enable()
        (self.get_logger().info if ok else self.get_logger().error)(f"enable on start: {message}")

    def _publish_state(self, sample: JointSample) -> None:  # receive thread
        self._state_pub.publish(joint_state(sample))

    def _publish_leader(self, sample: JointSample) -> None:  # receive thread
        self._leader_pub.publish(joint_state(sample))

    def _publish_diagnostics(self) -> None:
        stamp = self.get_clock().now().to_msg()
        self._diag_pub.publish(diagnostic_array(
            self._reporter.report(), "piper_driver: arm",
            f"{self.config.interface}:{self.config.channel}", stamp))

    def _on_chunk(self, msg: JointTrajectory) -> None:
        try:
            self._refuse_in_observer_mode("action chunk")
            self.loop.submit_chunk(*trajectory_parts(msg))
        except CommandRejected as e:
            self._rejections.warning(e.reason, f"action chunk rejected: {e}")

    def _on_command(self, msg: JointState) -> None:
        try:
            self._refuse_in_observer_mode("joint command")
            self.loop.submit_joint_command(list(msg.name), list(msg.position))
        except CommandRejected as e:
            self._rejections.warning(e.reason, f"joint command rejected: {e}")

    def _refuse_in_observer_mode(self, what: str) -> None:
        if self._observer:
            raise self.loop.reject("observer_mode", f"{what} in observer mode, which never "
                                                    "commands")

    def _service(self, action: str) -> Callable[[Trigger.Request, Trigger.Response],
                                                Trigger.Response]:
        def call(request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
            if self._observer and action not in OBSERVER_ACTIONS:
                response.success, response.message = False, "observer mode never commands"
            else:
                response.success, response.message = getattr(self.loop, action)()
            self.get_logger().info(f"{action}: {response.message}")
            return response
        return call

    def destroy_node(self) -> None:
        self.loop.close()
        self.arm.close()
        logging.getLogger("piper_driver").removeHandler(self._log_handler)
        super().destroy_node()


main = node_main(PiperDriverNode)
