"""An rclpy node inside the test process, on the test's private ROS domain."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data

from audio_vla_core.ros.qos import DIAGNOSTICS


class Received:
    """Messages collected by a subscription, with their arrival times (monotonic s)."""

    def __init__(self) -> None:
        self.messages: list[Any] = []
        self.arrivals: list[float] = []
        self._lock = threading.Lock()

    def add(self, msg: Any) -> None:
        with self._lock:
            self.messages.append(msg)
            self.arrivals.append(time.monotonic())

    def __len__(self) -> int:
        with self._lock:
            return len(self.messages)


class GraphProbe:
    """Spins a node in a background thread; subscriptions record into ``Received`` buffers."""

    def __init__(self, domain_id: int, name: str = "test_probe") -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = Node(name, context=self.context)
        self._executor = SingleThreadedExecutor(context=self.context)
        self._executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set() and self.context.ok():
            self._executor.spin_once(timeout_sec=0.05)

    def subscribe(
        self,
        msg_type: type,
        topic: str,
        qos: QoSProfile = qos_profile_sensor_data,
        raw: bool = False,
    ) -> Received:
        """``raw=True`` keeps the serialized bytes (no conversion to Python objects per message);
        decode them with ``rclpy.serialization.deserialize_message``."""
        received = Received()
        self.node.create_subscription(msg_type, topic, received.add, qos, raw=raw)
        return received

    def call(self, srv_type: type, name: str, request: Any, timeout: float = 5.0) -> Any:
        client = self.node.create_client(srv_type, name)
        if not client.wait_for_service(timeout_sec=timeout):
            raise AssertionError(f"service {name} not available after {timeout} s")
        future = client.call_async(request)
        deadline = time.monotonic() + timeout
        while not future.done():
            if time.monotonic() > deadline:
                raise AssertionError(f"service {name} did not answer within {timeout} s")
            time.sleep(0.01)
        return future.result()

    def run(self, fn: Callable[[Node], Any]) -> Any:
        return fn(self.node)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        self._executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def diagnostics_of(
    probe: GraphProbe, prefix: str = "", suffix: str = ""
) -> Callable[[], dict[str, Any] | None]:
    """A function giving the newest /diagnostics status whose name starts with ``prefix`` and
    ends with ``suffix``, as a dict of its level, message and values."""
    received = probe.subscribe(DiagnosticArray, "/diagnostics", DIAGNOSTICS)

    def latest() -> dict[str, Any] | None:
        for array in reversed(list(received.messages)):
            for status in array.status:
                if status.name.startswith(prefix) and status.name.endswith(suffix):
                    return {
                        "level": status.level,
                        "message": status.message,
                        **{kv.key: kv.value for kv in status.values},
                    }
        return None

    return latest
