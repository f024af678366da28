"""What one training sample holds and which recorded topics it comes from."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from audio_vla_core.errors import ConfigError

if TYPE_CHECKING:
    from audio_vla_core.model.config import ModelConfig

JOINT_NAMES = ("joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "gripper")
NS = 1_000_000_000


@dataclass(frozen=True)
class DatasetSpec:
    """Sample layout and topic names; the defaults are the suite's recording layout.

    ``image_size=None`` keeps the cameras' own resolution (the LeRobot export); training
    resizes to 224 px so a batch is small to move, and the model resizes to its towers' size.
    """

    cameras: tuple[str, ...] = ("third_person", "wrist")
    camera_topic: str = "/cameras/{camera}/image_raw"
    audio_topic: str = "/contact_mic/audio"
    proprio_topic: str = "/piper/joint_states"
    action_topic: str = "/teleop/leader_joint_states"
    joint_names: tuple[str, ...] = JOINT_NAMES
    fps: int = 25
    chunk_size: int = 25
    audio_samples: int = 1764
    audio_channels: int = 2
    sample_rate: int = 44100
    image_size: int | None = 224

    def __post_init__(self) -> None:
        if NS % self.fps:
            raise ConfigError(f"fps {self.fps} does not divide a second into whole nanoseconds")
        for key in ("chunk_size", "audio_samples", "audio_channels", "sample_rate"):
            if getattr(self, key) < 1:
                raise ConfigError(f"dataset {key} must be >= 1, got {getattr(self, key)}")
        if self.image_size is not None and self.image_size < 1:
            raise ConfigError(f"dataset image_size must be >= 1, got {self.image_size}")

    @property
    def step_ns(self) -> int:
        return NS // self.fps

    @property
    def audio_window_ns(self) -> int:
        """How long the audio window lasts, rounded up to whole nanoseconds."""
        return -(-self.audio_samples * NS // self.sample_rate)

    def topic_of(self, camera: str) -> str:
        return self.camera_topic.format(camera=camera)

    @classmethod
    def for_model(cls, config: ModelConfig, image_size: int | None = 224) -> DatasetSpec:
        """The layout a model config consumes: its cameras, chunk length and audio chunk."""
        if not config.action_dim == config.proprio_dim == len(JOINT_NAMES):
            raise ConfigError(f"the recorded joint states have {len(JOINT_NAMES)} values; "
                              f"the model wants {config.proprio_dim} proprio and "
                              f"{config.action_dim} action dimensions")
        return cls(
            cameras=config.vision.cameras,
            chunk_size=config.chunk_size,
            audio_samples=config.audio.samples,
            audio_channels=config.audio.channels,
            sample_rate=config.audio.sample_rate,
            image_size=image_size,
        )
