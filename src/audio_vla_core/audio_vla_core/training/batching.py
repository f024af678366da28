"""Samples -> model tensors: the observation batch, the action chunks and their mask."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np
import torch
from transformers import PreTrainedTokenizerBase

from audio_vla_core.data.sample import Sample
from audio_vla_core.model.config import ModelConfig
from audio_vla_core.model.observation import ModelInputs, collate


@dataclass
class Batch:
    inputs: ModelInputs
    actions: torch.Tensor  # [B, K, D] robot units
    action_mask: torch.Tensor  # [B, K] bool

    def to(self, device: torch.device) -> Batch:
        moved = {f.name: None if (v := getattr(self.inputs, f.name)) is None
                 else v.to(device, non_blocking=True) for f in fields(self.inputs)}
        return Batch(ModelInputs(**moved), self.actions.to(device, non_blocking=True),
                     self.action_mask.to(device, non_blocking=True))


class Collator:
    """``collate_fn`` for DataLoader workers: validates and batches on the CPU."""

    def __init__(self, config: ModelConfig, tokenizer: PreTrainedTokenizerBase) -> None:
        self.config = config
        self.tokenizer = tokenizer

    def __call__(self, samples: Sequence[Sample]) -> Batch:
        inputs = collate([s.observation() for s in samples], self.config, self.tokenizer,
                         torch.device("cpu"))
        return Batch(inputs, torch.from_numpy(np.stack([s.actions for s in samples])),
                     torch.from_numpy(np.stack([s.action_mask for s in samples])))
