"""Parameters of ``sim_node`` (one frozen dataclass; params file ros2_ws/params/workcell.yaml)."""

from __future__ import annotations

from dataclasses import dataclass

from audio_vla_core import validation
from audio_vla_sim.layout import TASKS

LEADERS = ("none", "expert", "sine")


@dataclass(frozen=True)
class SimNodeConfig:
    task: str = "EAWM"  # which tool the hand holds and which objects are on the table
    slcan: str = ""  # required: where the SLCAN pty's symlink is made (the driver's channel)
    leader: str = "none"  # none | expert (scripted demonstration) | sine (piper-sim's)
    leader_period_s: float = 6.0  # sine leader's loop
    expert_speed: float = 1.0  # expert motion speed factor
    enabled: bool = False  # start with motors enabled in CAN control (always with a leader)
    feedback_hz: float = 200.0
    realtime_priority: int = 0  # SCHED_FIFO priority of the physics/CAN threads (0 = normal)
    camera_width: int = 320
    camera_height: int = 240
    camera_fps: float = 30.0
    third_person_namespace: str = "/cameras/third_person"
    wrist_namespace: str = "/cameras/wrist"
    publish_compressed: bool = True
    jpeg_quality: int = 90
    audio_topic: str = "/contact_mic/audio"
    sound_library: str = ""  # folder with index.csv; "" = the shipped synthesised library
    scale_topic: str = "/scale/reading"
    scale_rate_hz: float = 10.0
    sim_joint_states_topic: str = "/sim/joint_states"  # MuJoCo's own joints (ground truth)
    sim_joint_states_hz: float = 50.0
    erase_min_force_n: float = 1.0
    mark_seed: int = 0
    diagnostics_period: float = 1.0

    def __post_init__(self) -> None:
        if self.task not in TASKS:
            raise ValueError(f"task must be one of {', '.join(TASKS)}, got {self.task!r}")
        if not self.slcan:
            raise ValueError("parameter 'slcan' is required: the path of the SLCAN link the "
                             "driver opens (e.g. /tmp/piper)")
        if self.leader not in LEADERS:
            raise ValueError(f"leader must be one of {', '.join(LEADERS)}, got {self.leader!r}")
        validation.check_rate("feedback_hz", self.feedback_hz)
        for name in ("camera_fps", "scale_rate_hz", "sim_joint_states_hz"):
            if getattr(self, name) != 0:  # 0 turns the output off
                validation.check_rate(name, getattr(self, name))
        if not (16 <= self.camera_width <= 1920 and 16 <= self.camera_height <= 1080):
            raise ValueError(f"camera size {self.camera_width}x{self.camera_height} is outside "
                             "16x16..1920x1080")
        if not 1 <= self.jpeg_quality <= 100:
            raise ValueError(f"jpeg_quality must be in 1..100, got {self.jpeg_quality}")
        validation.check_positive("expert_speed", self.expert_speed, 100)
        validation.check_period("leader_period_s", self.leader_period_s)
        validation.check_period("diagnostics_period", self.diagnostics_period)
        validation.check_range("erase_min_force_n", self.erase_min_force_n, 0, 1000)
        if self.mark_seed < 0:
            raise ValueError(f"mark_seed must be >= 0 (a numpy seed), got {self.mark_seed}")
        if not 0 <= self.realtime_priority <= 99:
            raise ValueError(
                f"realtime_priority must be 0 (off) or 1..99, got {self.realtime_priority}")
        for name in ("third_person_namespace", "wrist_namespace", "audio_topic", "scale_topic",
                     "sim_joint_states_topic"):
            validation.check_topic(name, getattr(self, name))
