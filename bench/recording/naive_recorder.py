"""The baseline recorder of bench_recorder.py: deserialising subscriptions, each message
serialized again and written with rosbags' rosbag2 Writer (MCAP storage). Not part of the suite."""

from __future__ import annotations

import signal
import sys
import threading
from pathlib import Path

import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosbags.rosbag2 import StoragePlugin, Writer

from audio_vla_core.recording import types
from audio_vla_core.ros.message_types import message_class

TOPICS = {
    "/cameras/third_person/image_raw": ("sensor_msgs/msg/Image", ReliabilityPolicy.BEST_EFFORT),
    "/cameras/wrist/image_raw": ("sensor_msgs/msg/Image", ReliabilityPolicy.BEST_EFFORT),
    "/contact_mic/audio": ("audio_vla_msgs/msg/AudioChunk", ReliabilityPolicy.RELIABLE),
    "/piper/joint_states": ("sensor_msgs/msg/JointState", ReliabilityPolicy.RELIABLE),
}


def main() -> None:
    out = Path(sys.argv[1])
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = Node("naive_recorder")
    writer = Writer(out, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    store = types.typestore()
    for topic, (type_name, reliability) in TOPICS.items():
        conn = writer.add_connection(topic, type_name, typestore=store)
        node.create_subscription(
            message_class(type_name),
            topic,
            lambda msg, c=conn: writer.write(
                c, node.get_clock().now().nanoseconds, serialize_message(msg)
            ),
            QoSProfile(depth=200, reliability=reliability),
        )
    while not stop.is_set():
        rclpy.spin_once(node, timeout_sec=0.1)
    writer.close()
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
