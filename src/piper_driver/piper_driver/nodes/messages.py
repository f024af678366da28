"""ROS message <-> plain data for the driver node."""
from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from piper_driver.assembly import JointSample
from piper_driver.diagnostics import Report
from piper_driver.limits import JOINT_NAMES


def to_time(seconds: float) -> Time:
    sec = math.floor(seconds)
    return Time(sec=int(sec), nanosec=min(int(round((seconds - sec) * 1e9)), 999_999_999))


def from_time(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def joint_state(sample: JointSample) -> JointState:
    msg = JointState()
    msg.header.stamp = to_time(sample.stamp)
    msg.name = list(JOINT_NAMES)
    msg.position = list(sample.positions)
    msg.velocity = list(sample.velocities)
    msg.effort = list(sample.efforts)
    return msg


def trajectory_parts(msg: JointTrajectory) -> tuple[list[str], list[float], list[list[float]],
                                                     float]:
    """(joint names, time_from_start s, positions per point, header stamp s)."""
    offsets = [p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in msg.points]
    points = [list(p.positions) for p in msg.points]
    return list(msg.joint_names), offsets, points, from_time(msg.header.stamp)


def diagnostic_array(report: Report, name: str, hardware_id: str, stamp: Time) -> DiagnosticArray:
    status = DiagnosticStatus(level=bytes([int(report.level)]), name=name,
                              message=report.message, hardware_id=hardware_id,
                              values=[KeyValue(key=k, value=v) for k, v in report.values.items()])
    array = DiagnosticArray(status=[status])
    array.header.stamp = stamp
    return array
