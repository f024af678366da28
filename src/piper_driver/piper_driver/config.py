"""The driver node's parameters as one frozen, validated config (no ROS here)."""
from __future__ import annotations

from dataclasses import dataclass

from audio_vla_core.validation import (
    MAX_SECONDS,
    check_period,
    check_positive,
    check_range,
    check_rate,
)
from piper_driver.arm import BusConfig
from piper_driver.chunk_executor import ExecutorConfig
from piper_driver.limits import DEFAULT_MAX_SPEED, PIPER_LOWER, PIPER_UPPER, JointLimits
from piper_driver.protocol import GRIPPER_MAX_EFFORT_NM

MODES = ("control", "observer")
MAX_BITRATE = 1_000_000  # classic CAN, which the Piper speaks


@dataclass(frozen=True)
class DriverConfig:
    """One field per ROS parameter of ``piper_driver_node`` (see ros2_ws/params/piper_driver.yaml).

    ``mode`` "control" runs the chunk executor; "observer" only listens (teleop recording) and
    refuses every command. Speeds are rad/s (gripper m/s); limits rad (gripper m) and may only
    be tighter than the arm's own.
    """

    interface: str = "socketcan"
    channel: str = "can0"
    bitrate: int = 1_000_000
    mode: str = "control"
    # Enable the motors and arm the executor once feedback arrives, as the /piper/enable service
    # would. For the simulator; on the real arm an operator enables it deliberately.
    enable_on_start: bool = False
    control_rate_hz: float = 25.0
    blend_steps: int = 0
    stale_feedback_s: float = 0.05
    max_joint_speed: tuple[float, ...] = DEFAULT_MAX_SPEED
    joint_lower_limits: tuple[float, ...] = PIPER_LOWER
    joint_upper_limits: tuple[float, ...] = PIPER_UPPER
    speed_percent: int = 100
    gripper_effort_nm: float = 1.0
    teleop_timeout_s: float = 0.5
    reconnect_min_s: float = 0.1
    reconnect_max_s: float = 2.0
    slcan_open_delay_s: float = 0.0
    realtime_priority: int = 50  # SCHED_FIFO for control (and receive, one lower); 0: off
    diagnostics_period_s: float = 1.0

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        if self.enable_on_start and self.mode == "observer":
            raise ValueError("enable_on_start needs mode 'control': an observer never commands")
        if not 1 <= self.speed_percent <= 100:
            raise ValueError(f"speed_percent must be in 1..100, got {self.speed_percent}")
        if not 0.0 <= self.gripper_effort_nm <= GRIPPER_MAX_EFFORT_NM:
            raise ValueError(f"gripper_effort_nm must be in 0..{GRIPPER_MAX_EFFORT_NM}, "
                             f"got {self.gripper_effort_nm}")
        if not 0 <= self.realtime_priority <= 99:
            raise ValueError(f"realtime_priority must be 0 (off) or 1..99, "
                             f"got {self.realtime_priority}")
        check_positive("bitrate", self.bitrate, MAX_BITRATE)
        check_rate("control_rate_hz", self.control_rate_hz)
        for name in ("stale_feedback_s", "teleop_timeout_s", "reconnect_min_s",
                     "reconnect_max_s", "diagnostics_period_s"):
            check_period(name, getattr(self, name))
        check_range("slcan_open_delay_s", self.slcan_open_delay_s, 0, MAX_SECONDS)
        self.bus_config()
        self.executor_config()

    def bus_config(self) -> BusConfig:
        return BusConfig(interface=self.interface, channel=self.channel, bitrate=self.bitrate,
                         reconnect_min_s=self.reconnect_min_s,
                         reconnect_max_s=self.reconnect_max_s,
                         slcan_open_delay_s=self.slcan_open_delay_s,
                         teleop_timeout_s=self.teleop_timeout_s,
                         realtime_priority=min(self.realtime_priority,
                                               max(self.realtime_priority - 1, 1)))

    def executor_config(self) -> ExecutorConfig:
        return ExecutorConfig(rate_hz=self.control_rate_hz, blend_steps=self.blend_steps,
                              stale_after_s=self.stale_feedback_s,
                              max_speed=self.max_joint_speed,
                              limits=JointLimits(self.joint_lower_limits, self.joint_upper_limits))
