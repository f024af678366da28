"""Inference: observations in, action chunks out (K x D, robot units).

On a GPU with bf16 support the weights are cast to bf16 and the forward runs under bf16
autocast, except the audio head (float32 throughout, see ``ESResNeXtFBSP.forward``) and the
normalisation bounds (joint angles would lose about 0.01 rad in bf16).
"""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch
from transformers import PreTrainedTokenizerBase

from audio_vla_core.errors import ConfigError
from audio_vla_core.model.checkpoint import load_checkpoint
from audio_vla_core.model.config import ModelConfig
from audio_vla_core.model.modeling import AudioVlaModel
from audio_vla_core.model.observation import Observation, collate

FULL_PRECISION = ("audio", "normalizer")


def bf16_supported(device: torch.device) -> bool:
    return device.type == "cuda" and torch.cuda.is_bf16_supported()


def prepare_for_inference(model: AudioVlaModel, device: torch.device,
                          bf16: bool) -> AudioVlaModel:
    """Move to ``device`` in eval mode; with ``bf16``, cast all but the full-precision parts."""
    model = model.to(device).eval()
    if bf16:
        for name, child in model.named_children():
            if name not in FULL_PRECISION:
                child.to(torch.bfloat16)
    return model


class Policy:
    """An Audio-VLA model ready to act; see :mod:`audio_vla_core.model.observation`."""

    def __init__(self, model: AudioVlaModel, tokenizer: PreTrainedTokenizerBase,
                 device: str | torch.device = "cpu", *, bf16: bool | None = None) -> None:
        model.normalizer.require()
        vocab = model.llm.config.vocab_size
        if len(tokenizer) > vocab:
            raise ConfigError(f"tokenizer has {len(tokenizer)} tokens, the backbone only {vocab}")
        self.device = torch.device(device)
        self.bf16 = bf16_supported(self.device) if bf16 is None else bf16
        self.model = prepare_for_inference(model, self.device, self.bf16)
        self.tokenizer = tokenizer

    @classmethod
    def from_checkpoint(cls, path: str | Path, device: str | torch.device = "cpu", *,
                        bf16: bool | None = None) -> Policy:
        model, tokenizer = load_checkpoint(path)
        return cls(model, tokenizer, device, bf16=bf16)

    @property
    def config(self) -> ModelConfig:
        return self.model.config

    @torch.inference_mode()
    def predict_batch(self, observations: Sequence[Observation]) -> np.ndarray:
        """``[B, K, D]`` float32 actions in robot units (rad, gripper m)."""
        inputs = collate(observations, self.config, self.tokenizer, self.device)
        with torch.autocast(self.device.type, dtype=torch.bfloat16, enabled=self.bf16):
            actions = self.model(inputs)
        return self.model.normalizer.unnormalize_actions(actions.float()).cpu().numpy()

    def predict(self, observation: Observation) -> np.ndarray:
        """One observation -> one ``K x D`` action chunk in robot units."""
        return self.predict_batch([observation])[0]
