"""The observation format the policy, the policy node and the dataset share, and its batching.

One observation is one control step (25 Hz):

- ``images``: camera name -> uint8 ``H x W x 3`` RGB, one entry per ``vision.cameras``
  (``third_person``, ``wrist``); any size, resized to the towers' input size.
- ``audio``: float32 ``[channels, samples]`` in [-1, 1] (one contact-mic chunk per finger,
  2 x 1764 at 44.1 kHz), or ``None`` for a ``vision_only`` model (ignored there if given).
- ``proprio``: float32 ``[7]`` in robot units: joint1..joint6 in rad, then the gripper in m.
- ``instruction``: the task in words.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import torch
from transformers import PreTrainedTokenizerBase

from audio_vla_core.model.config import ModelConfig
from audio_vla_core.model.errors import ObservationError
from audio_vla_core.model.tokenizer import encode_instructions
from audio_vla_core.model.vision import image_to_pixels


@dataclass(frozen=True)
class Observation:
    images: Mapping[str, np.ndarray]
    audio: np.ndarray | None
    proprio: np.ndarray
    instruction: str


@dataclass
class ModelInputs:
    """A batch as tensors. ``language_mask=None`` means no padding; ``audio`` may be None only
    for ``vision_only`` models. ``proprio`` is in robot units (the model normalises it)."""

    input_ids: torch.Tensor
    language_mask: torch.Tensor | None
    pixels: torch.Tensor
    audio: torch.Tensor | None
    proprio: torch.Tensor

    @property
    def batch_size(self) -> int:
        return self.input_ids.shape[0]


def _camera_pixels(obs: Observation, config: ModelConfig, device: torch.device) -> torch.Tensor:
    cameras = config.vision.cameras
    if set(obs.images) != set(cameras):
        raise ObservationError(
            f"images for cameras {sorted(obs.images)}, the model expects {list(cameras)}"
        )
    return torch.stack([image_to_pixels(np.asarray(obs.images[c]), config.vision.image_size,
                                        device) for c in cameras])


def _describe(value: object) -> str:
    if isinstance(value, np.ndarray):
        return f"{value.dtype} {list(value.shape)}"
    return type(value).__name__


def _audio(obs: Observation, config: ModelConfig) -> torch.Tensor:
    expected = (config.audio.channels, config.audio.samples)
    audio = obs.audio
    if not isinstance(audio, np.ndarray) or audio.dtype != np.float32 or audio.shape != expected:
        raise ObservationError(f"audio must be float32 [channels, samples] = {list(expected)}, "
                               f"got {_describe(audio)}")
    return torch.from_numpy(audio)


def _proprio(obs: Observation, config: ModelConfig) -> torch.Tensor:
    proprio = np.asarray(obs.proprio, dtype=np.float32)
    if proprio.shape != (config.proprio_dim,) or not np.isfinite(proprio).all():
        raise ObservationError(f"proprio must be {config.proprio_dim} finite values "
                               f"(6 joints in rad, gripper in m), got {proprio.tolist()}")
    return torch.from_numpy(proprio)


def collate(observations: Sequence[Observation], config: ModelConfig,
            tokenizer: PreTrainedTokenizerBase, device: torch.device) -> ModelInputs:
    """Validate and batch observations; images are resized on ``device``."""
    if not observations:
        raise ObservationError("no observations to batch")
    input_ids, mask = encode_instructions(tokenizer, [o.instruction for o in observations],
                                          config.llm)
    audio = None
    if not config.vision_only:
        audio = torch.stack([_audio(o, config) for o in observations]).to(device)
    return ModelInputs(
        input_ids=input_ids.to(device),
        language_mask=mask.to(device),
        pixels=torch.stack([_camera_pixels(o, config, device) for o in observations]),
        audio=audio,
        proprio=torch.stack([_proprio(o, config) for o in observations]).to(device),
    )
