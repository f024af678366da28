"""QoS of the suite's topics, in one place so publishers and subscribers always match.

Audio and joint states are RELIABLE: a reliable publisher serves both reliable subscribers (the
recorder, which must not lose data) and best-effort ones, while a best-effort publisher would
refuse a reliable subscriber. Images are BEST_EFFORT: a late frame is worth less than the next.
"""

from __future__ import annotations

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)

AUDIO = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=50,  # 2 s of 25 Hz chunks
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
IMAGE = qos_profile_sensor_data
DIAGNOSTICS = QoSProfile(depth=10)
# TCR scores: final ones reliable and kept for late subscribers (the last 10 episodes).
TCR_FINAL = QoSProfile(
    depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
TCR_LIVE = QoSProfile(
    depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE
)
