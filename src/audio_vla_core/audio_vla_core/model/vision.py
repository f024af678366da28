"""Vision towers (transformers DINOv2 and SigLIP) whose patch features are concatenated per image.

Each tower sees every camera image at ``image_size``; its patch tokens (class and register
tokens dropped) from ``feature_layer`` are concatenated channel-wise across towers, giving
``(image_size / patch)^2`` tokens per image of width ``sum(tower hidden sizes)``.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn
from transformers import (
    Dinov2Config,
    Dinov2Model,
    PreTrainedModel,
    SiglipVisionConfig,
    SiglipVisionModel,
)

from audio_vla_core.errors import ConfigError
from audio_vla_core.model.config import TowerConfig, VisionConfig
from audio_vla_core.model.errors import ObservationError


@dataclass(frozen=True)
class TowerFamily:
    """How to build one transformers ViT family and where its transformer blocks live."""

    config_class: type
    model_class: type[PreTrainedModel]
    blocks: Callable[[PreTrainedModel], nn.ModuleList]
    # Overrides applied to every config of the family (parts Audio-VLA never uses).
    overrides: tuple[tuple[str, Any], ...] = ()


TOWERS: dict[str, TowerFamily] = {
    "dinov2": TowerFamily(Dinov2Config, Dinov2Model, lambda m: m.encoder.layer),
    # Only patch tokens are used, so SigLIP's attention-pooling head is not built.
    "siglip": TowerFamily(SiglipVisionConfig, SiglipVisionModel,
                          lambda m: m.encoder.layers,
                          overrides=(("vision_use_head", False),)),
}


def build_tower(config: TowerConfig) -> PreTrainedModel:
    """A tower from its local directory (``local_files_only``) or from ``hf_config``."""
    try:
        family = TOWERS[config.family]
    except KeyError:
        raise ConfigError(
            f"unknown vision tower family {config.family!r}; known: {', '.join(TOWERS)}"
        ) from None
    overrides = dict(family.overrides)
    if config.pretrained:
        model = family.model_class.from_pretrained(
            config.pretrained, local_files_only=True, dtype=torch.get_default_dtype(), **overrides
        )
    else:
        model = family.model_class(family.config_class(**{**config.hf_config, **overrides}))
    blocks = family.blocks(model)
    keep = len(blocks) + config.feature_layer + 1
    if keep < 1:
        raise ConfigError(f"tower {config.family}: feature_layer {config.feature_layer} "
                          f"is deeper than its {len(blocks)} blocks")
    del blocks[keep:]
    model.config.num_hidden_layers = keep
    return model


class VisionEncoder(nn.Module):
    """``[B, cameras, 3, S, S]`` in [0, 1] -> ``[B, cameras * patches, feature_dim]``."""

    def __init__(self, config: VisionConfig) -> None:
        super().__init__()
        self.config = config
        self.towers = nn.ModuleList(build_tower(t) for t in config.towers)
        for tower, spec in zip(self.towers, config.towers, strict=True):
            patch = tower.config.patch_size
            if patch != config.patch_size:
                raise ConfigError(f"tower {spec.family} has patch size {patch}, "
                                  f"vision.patch_size is {config.patch_size}")
        self.register_buffer("mean", torch.tensor([t.mean for t in config.towers]).view(
            -1, 1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor([t.std for t in config.towers]).view(
            -1, 1, 3, 1, 1), persistent=False)

    @property
    def feature_dim(self) -> int:
        return sum(t.config.hidden_size for t in self.towers)

    def forward(self, pixels: torch.Tensor) -> torch.Tensor:
        batch, cameras = pixels.shape[:2]
        images = pixels.flatten(0, 1)
        patches = self.config.tokens_per_image
        features = []
        for i, tower in enumerate(self.towers):
            normalized = ((images - self.mean[i]) / self.std[i]).to(tower.dtype)
            hidden = tower(pixel_values=normalized, output_hidden_states=True).hidden_states[-1]
            # Class and register tokens come first in both families; patch tokens are the rest.
            features.append(hidden[:, -patches:])
        return torch.cat(features, dim=-1).reshape(batch, cameras * patches, -1)


def image_to_pixels(image: np.ndarray, size: int, device: torch.device) -> torch.Tensor:
    """One uint8 ``H x W x 3`` RGB image -> ``[3, size, size]`` float in [0, 1] (antialiased)."""
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
        raise ObservationError(
            f"images must be uint8 H x W x 3 RGB, got {image.dtype} {list(image.shape)}"
        )
    x = torch.from_numpy(np.ascontiguousarray(image)).to(device).permute(2, 0, 1)[None].float()
    x = F.interpolate(x, size=(size, size), mode="bilinear", antialias=True, align_corners=False)
    return (x[0] / 255.0).clamp_(0.0, 1.0)

