"""Configuration of the policy node (one ROS parameter per field)."""

from __future__ import annotations

import re
from dataclasses import dataclass

from audio_vla_core.validation import (
    check_names,
    check_period,
    check_range,
    check_rate,
    check_topic,
    check_topics,
)

JOINT_NAMES = ("joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "gripper")
# The torch devices the node runs the policy on (torch.device fails on others as a RuntimeError
# far from the parameter).
_DEVICE = re.compile(r"cpu|mps|cuda(:\d+)?")
MAX_CPU_THREADS = 1024


@dataclass(frozen=True)
class PolicyConfig:
    checkpoint: str = ""
    instruction: str = ""
    device: str = "cpu"
    # Torch threads on the CPU. One leaves the other cores to the sensor nodes and DDS; torch's
    # default (all cores) oversubscribes a small machine and slows every process down.
    cpu_threads: int = 1
    rate_hz: float = 25.0
    # Ticks between two inferences: 5 at 25 Hz replans a 1 s chunk five times a second.
    replan_every: int = 5
    image_max_age: float = 0.1
    audio_max_age: float = 0.1
    joints_max_age: float = 0.05
    # One topic per camera of the model, in the model's camera order.
    camera_topics: tuple[str, ...] = ("/cameras/third_person/image_raw", "/cameras/wrist/image_raw")
    audio_topic: str = "/contact_mic/audio"
    joint_topic: str = "/piper/joint_states"
    joint_names: tuple[str, ...] = JOINT_NAMES
    chunk_topic: str = "/policy/action_chunk"
    autostart: bool = True
    warmup: bool = True

    def __post_init__(self) -> None:
        if not self.checkpoint:
            raise ValueError("parameter 'checkpoint' is empty: give a checkpoint directory")
        if not _DEVICE.fullmatch(self.device):
            raise ValueError(f"device must be cpu, cuda, cuda:N or mps, got {self.device!r}")
        check_range("cpu_threads", self.cpu_threads, 1, MAX_CPU_THREADS)
        check_rate("rate_hz", self.rate_hz)
        if self.replan_every < 1:
            raise ValueError(f"replan_every must be >= 1, got {self.replan_every}")
        for name in ("image_max_age", "audio_max_age", "joints_max_age"):
            check_period(name, getattr(self, name))
        check_topics("camera_topics", self.camera_topics)
        for name in ("audio_topic", "joint_topic", "chunk_topic"):
            check_topic(name, getattr(self, name))
        check_names("joint_names", self.joint_names)
