"""SerializedReceiver in one process: batches with the middleware's receive times, flush, the
executor fallback (chosen, and after the thread fails), idempotent close."""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Iterator

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from std_msgs.msg import UInt32

from audio_vla_core.ros.receiver import Received, SerializedReceiver
from support.processes import wait_for

QOS = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE)


class Graph:
    """A node with a spinning executor; ``batches`` collects what the receiver hands over."""

    def __init__(self) -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
        self.node = Node("receiver_test", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.batches: list[tuple[str, list[Received]]] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.02)

    def on_batch(self, batch: list[Received]) -> None:
        self.batches.append((threading.current_thread().name, batch))

    def received(self) -> list[Received]:
        return [m for _, batch in list(self.batches) for m in batch]

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture
def graph() -> Iterator[Graph]:
    g = Graph()
    yield g
    g.close()


def publish(graph: Graph, topic: str, values: range) -> None:
    pub = graph.node.create_publisher(UInt32, topic, QOS)
    wait_for(lambda: pub.get_subscription_count() > 0, 10, f"a subscriber on {topic}")
    for value in values:
        pub.publish(UInt32(data=value))
        time.sleep(0.002)


def test_batches_carry_every_message_and_its_receive_time(graph):
    receiver = SerializedReceiver(graph.node, graph.on_batch, batch_period=0.02)
    receiver.subscribe(UInt32, "/numbers", QOS)
    before = time.time_ns()
    publish(graph, "/numbers", range(200))
    assert receiver.flush()
    after = time.time_ns()
    got = graph.received()
    assert [deserialize_message(m.data, UInt32).data for m in got] == list(range(200))
    assert all(m.topic == "/numbers" for m in got)
    received = [m.received_ns for m in got]
    assert received == sorted(received) and before <= received[0] and received[-1] <= after
    assert all(m.sent_ns <= m.received_ns for m in got)
    # Batched on the receiver's own thread: far fewer hand-overs than messages.
    assert receiver.threaded and {name for name, _ in graph.batches} == {"receiver"}
    assert len(graph.batches) < 100
    receiver.close()
    receiver.close()


def test_a_topic_subscribed_later_joins_the_wait_set(graph):
    receiver = SerializedReceiver(graph.node, graph.on_batch)
    receiver.subscribe(UInt32, "/first", QOS)
    publish(graph, "/first", range(3))
    receiver.subscribe(UInt32, "/second", QOS)
    publish(graph, "/second", range(3))
    assert receiver.flush()
    assert [m.topic for m in graph.received()] == ["/first"] * 3 + ["/second"] * 3
    receiver.close()


def test_executor_fallback_when_asked(graph):
    receiver = SerializedReceiver(graph.node, graph.on_batch, threaded=False)
    assert not receiver.threaded
    receiver.subscribe(UInt32, "/numbers", QOS)
    publish(graph, "/numbers", range(20))
    wait_for(lambda: len(graph.received()) == 20, 5, "20 messages through the executor")
    assert all(len(batch) == 1 and name != "receiver" for name, batch in graph.batches)
    assert receiver.flush()  # nothing is held back in this mode
    receiver.close()


def test_executor_takes_over_when_the_thread_fails(graph, monkeypatch):
    def broken(subscriptions):
        raise RuntimeError("take failed")

    monkeypatch.setattr(SerializedReceiver, "_take", staticmethod(broken))
    receiver = SerializedReceiver(graph.node, graph.on_batch)
    receiver.subscribe(UInt32, "/numbers", QOS)
    publish(graph, "/numbers", range(1))
    wait_for(lambda: not receiver.threaded, 5, "the receiver thread to give up")
    assert "take failed" in receiver.error
    publish(graph, "/numbers", range(1, 10))
    wait_for(lambda: len(graph.received()) == 10, 5, "all messages through the executor")
    values = [deserialize_message(m.data, UInt32).data for m in graph.received()]
    assert values == list(range(10)), "the message waiting when the thread failed is kept"
    receiver.close()
