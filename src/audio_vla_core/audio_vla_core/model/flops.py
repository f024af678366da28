"""Parameter and FLOP counts of a config, computed on the meta device (no weights allocated).

A forward over shape-only tensors under torch's FlopCounterMode counts every matmul,
convolution and attention product (2 FLOPs per multiply-add), so ``paper`` (7.6 B
parameters) is counted on a laptop in seconds.
"""
from __future__ import annotations

from dataclasses import dataclass

import torch
from torch.utils.flop_counter import FlopCounterMode

from audio_vla_core.model.config import ModelConfig
from audio_vla_core.model.modeling import AudioVlaModel
from audio_vla_core.model.observation import ModelInputs

ROOT = "AudioVlaModel"


@dataclass(frozen=True)
class ComponentSummary:
    name: str
    params: int
    trainable: int
    flops: int


@dataclass(frozen=True)
class ModelSummary:
    config: ModelConfig
    language_tokens: int
    batch_size: int
    components: tuple[ComponentSummary, ...]

    @property
    def params(self) -> int:
        return sum(c.params for c in self.components)

    @property
    def trainable(self) -> int:
        return sum(c.trainable for c in self.components)

    @property
    def flops(self) -> int:
        return sum(c.flops for c in self.components)

    @property
    def sequence_length(self) -> int:
        return self.language_tokens + self.config.non_language_tokens()


def dummy_inputs(config: ModelConfig, batch_size: int, language_tokens: int,
                 device: torch.device | str) -> ModelInputs:
    """Zero inputs of the shapes a real batch has (no padding)."""
    size = config.vision.image_size
    audio = None if config.vision_only else torch.zeros(
        batch_size, config.audio.channels, config.audio.samples, device=device)
    return ModelInputs(
        input_ids=torch.zeros(batch_size, language_tokens, dtype=torch.long, device=device),
        language_mask=None,
        pixels=torch.zeros(batch_size, len(config.vision.cameras), 3, size, size, device=device),
        audio=audio,
        proprio=torch.zeros(batch_size, config.proprio_dim, device=device),
    )


def summarize(config: ModelConfig, *, language_tokens: int = 32,
              batch_size: int = 1) -> ModelSummary:
    """Per-component parameters (total, trainable) and FLOPs of one forward."""
    with torch.device("meta"):
        model = AudioVlaModel(config).eval()
    counter = FlopCounterMode(display=False, depth=2)
    with counter, torch.no_grad():
        model(dummy_inputs(config, batch_size, language_tokens, "meta"))
    flops = counter.get_flop_counts()
    components = []
    for name, module in model.named_children():
        params = list(module.parameters())
        components.append(ComponentSummary(
            name=name,
            params=sum(p.numel() for p in params),
            trainable=sum(p.numel() for p in params if p.requires_grad),
            flops=int(sum(flops.get(f"{ROOT}.{name}", {}).values())),
        ))
    return ModelSummary(config, language_tokens, batch_size, tuple(components))
