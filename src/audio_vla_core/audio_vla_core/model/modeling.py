"""The Audio-VLA policy network: encoders, projectors, Llama backbone and action head.

Sequence per sample: ``[language; vision; audio; proprio; K*D action embeddings]``, one
bidirectional forward; the action positions' hidden states become K x D actions in [-1, 1].
"""
from __future__ import annotations

import torch
from torch import nn

from audio_vla_core.model.audio import ESResNeXtFBSP, load_head_weights
from audio_vla_core.model.backbone import build_llm, run_llm
from audio_vla_core.model.config import LoraSpec, ModelConfig
from audio_vla_core.model.errors import ObservationError
from audio_vla_core.model.heads import MLP, ActionHead
from audio_vla_core.model.lora import apply_lora, freeze, is_lora_parameter
from audio_vla_core.model.normalization import Normalizer
from audio_vla_core.model.observation import ModelInputs
from audio_vla_core.model.vision import VisionEncoder


def build_audio_head(config: ModelConfig) -> ESResNeXtFBSP:
    """The audio head, with AudioCLIP's weights when ``audio.pretrained`` names a file."""
    head = ESResNeXtFBSP(config.audio.head)
    if config.audio.pretrained:
        load_head_weights(head, config.audio.pretrained)
    return head


def masked_l1(pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor | None) -> torch.Tensor:
    """Mean absolute error over the chunk steps where ``mask [B, K]`` is True (not padding)."""
    error = (pred.float() - target.float()).abs()
    if mask is None:
        return error.mean()
    weights = mask[..., None].to(error.dtype).expand_as(error)
    return (error * weights).sum() / weights.sum().clamp(min=1.0)


class AudioVlaModel(nn.Module):
    """See the module docstring. Pretrained parts load from the local paths in ``config``."""

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        self.config = config
        self.llm = build_llm(config.llm)
        hidden = self.llm.config.hidden_size
        self.vision = VisionEncoder(config.vision)
        self.vision_projector = nn.Linear(self.vision.feature_dim, hidden)
        self.audio: ESResNeXtFBSP | None = None
        self.audio_projector: MLP | None = None
        if not config.vision_only:
            self.audio = build_audio_head(config)
            self.audio_projector = MLP(config.audio.head.embed_dim, hidden, hidden, layers=3)
        self.proprio_projector = MLP(config.proprio_dim, hidden, hidden, layers=2)
        self.action_queries = nn.Embedding(config.action_tokens, hidden)
        nn.init.normal_(self.action_queries.weight, std=0.02)
        self.action_head = ActionHead(hidden, config.action_dim)
        self.normalizer = Normalizer(config)
        self._set_trainable()

    def _set_trainable(self) -> None:
        cfg = self.config
        components: list[tuple[nn.Module, LoraSpec | None, str]] = [
            (tower, cfg.vision.lora, f"vision tower {spec.family}")
            for tower, spec in zip(self.vision.towers, cfg.vision.towers, strict=True)
        ]
        if not cfg.llm.train_base:
            components.append((self.llm, cfg.llm.lora, "llm"))
        if self.audio is not None:
            components.append((self.audio, cfg.audio.lora if cfg.audio_lora else None, "audio"))
        for module, spec, name in components:
            if spec is None:
                freeze(module)
            else:
                apply_lora(module, spec, name)

    def train(self, mode: bool = True) -> AudioVlaModel:
        """As nn.Module.train, but a frozen audio encoder keeps its BatchNorm statistics."""
        super().train(mode)
        if self.audio is not None and not self.config.audio_lora:
            self.audio.eval()
        return self

    def pretrained_prefixes(self) -> list[str]:
        """State-dict prefixes whose frozen base weights come from local pretrained files."""
        cfg = self.config
        prefixes = [f"vision.towers.{i}." for i, t in enumerate(cfg.vision.towers) if t.pretrained]
        if cfg.llm.pretrained:
            prefixes.append("llm.")
        if self.audio is not None and cfg.audio.pretrained:
            prefixes.append("audio.")
        return prefixes

    def checkpoint_keys(self) -> list[str]:
        """What a checkpoint stores: everything but frozen base weights that load from files.

        So adapters, projectors, heads, every buffer (BatchNorm running statistics and
        normalisation bounds included) and any component built from config are saved.
        """
        prefixes = tuple(self.pretrained_prefixes())
        params = {name for name, _ in self.named_parameters()}
        return [k for k in self.state_dict()
                if k not in params or is_lora_parameter(k) or not k.startswith(prefixes)]

    def embed(self, inputs: ModelInputs) -> tuple[torch.Tensor, torch.Tensor | None]:
        """The backbone's input sequence ``[B, S, H]`` and its padding mask (None: no padding)."""
        batch = inputs.batch_size
        parts = [self.llm.embed_tokens(inputs.input_ids),
                 self.vision_projector(self.vision(inputs.pixels))]
        if self.audio is not None:
            if inputs.audio is None:
                raise ObservationError("this model listens: audio [B, channels, samples] needed")
            channels = inputs.audio.shape[1]
            features = self.audio(inputs.audio.flatten(0, 1)).reshape(batch, channels, -1)
            parts.append(self.audio_projector(features))
        proprio = self.normalizer.proprio(inputs.proprio)
        parts.append(self.proprio_projector(proprio)[:, None])
        parts.append(self.action_queries.weight.expand(batch, -1, -1))
        dtype = parts[0].dtype
        embeds = torch.cat([p.to(dtype) for p in parts], dim=1)
        mask = None
        if inputs.language_mask is not None:
            rest = embeds.shape[1] - inputs.language_mask.shape[1]
            mask = torch.cat([inputs.language_mask.bool(), inputs.language_mask.new_ones(
                batch, rest, dtype=torch.bool)], dim=1)
        return embeds, mask

    def forward(self, inputs: ModelInputs) -> torch.Tensor:
        """Normalised actions ``[B, K, D]`` in [-1, 1]."""
        embeds, mask = self.embed(inputs)
        hidden = run_llm(self.llm, embeds, mask)
        return self.action_head(hidden[:, -self.config.action_tokens:])

    def loss(self, inputs: ModelInputs, actions: torch.Tensor,
             action_mask: torch.Tensor | None = None) -> torch.Tensor:
        """L1 against ``actions [B, K, D]`` in robot units; ``action_mask [B, K]`` drops padding."""
        self.normalizer.require()
        return masked_l1(self(inputs), self.normalizer.actions(actions), action_mask)
