"""The Llama backbone, run once over the whole sequence with bidirectional attention.

Action chunks are decoded in parallel (OpenVLA-OFT): the K*D empty action embeddings must see
each other and everything before them, so causal masking is switched off
(``config.is_causal = False`` makes transformers build a bidirectional padding mask).
"""
from __future__ import annotations

import torch
from transformers import LlamaConfig, LlamaModel

from audio_vla_core.model.config import LlmConfig


def build_llm(config: LlmConfig) -> LlamaModel:
    """``LlamaModel`` from a local directory (a LlamaForCausalLM checkpoint is fine) or config."""
    if config.pretrained:
        model = LlamaModel.from_pretrained(config.pretrained, local_files_only=True,
                                           dtype=torch.get_default_dtype())
    else:
        model = LlamaModel(LlamaConfig(**config.hf_config))
    model.config.is_causal = False
    model.config.use_cache = False
    return model


def run_llm(llm: LlamaModel, embeds: torch.Tensor, mask: torch.Tensor | None) -> torch.Tensor:
    """Last hidden states for ``embeds [B, S, H]``; ``mask [B, S]`` marks real tokens.

    Positions count only real tokens, so a left-padded sample gets the positions (and
    therefore the output) it would have unpadded.
    """
    if mask is None:
        positions = torch.arange(embeds.shape[1], device=embeds.device)[None]
    else:
        positions = (mask.long().cumsum(-1) - 1).clamp(min=0)
    return llm(inputs_embeds=embeds, attention_mask=mask, position_ids=positions,
               use_cache=False).last_hidden_state
