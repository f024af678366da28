"""Configuration of the policy node (one ROS parameter per field)."""

from __future__ import annotations

from dataclasses import dataclass

JOINT_NAMES = ("joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "gripper")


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
        if self.cpu_threads < 1:
            raise ValueError("cpu_threads must be >= 1")
        if self.rate_hz <= 0 or self.replan_every < 1:
            raise ValueError("rate_hz must be > 0 and replan_every >= 1")
        if min(self.image_max_age, self.audio_max_age, self.joints_max_age) <= 0:
            raise ValueError("the *_max_age limits must be > 0")
