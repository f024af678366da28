"""The Llama backbone: bidirectional attention, padding-invariant positions, local loading."""
from __future__ import annotations

from pathlib import Path

import torch
from transformers import LlamaConfig, LlamaForCausalLM

from audio_vla_core.model.backbone import build_llm, run_llm
from audio_vla_core.model.config import LlmConfig, preset

TINY = preset("tiny").llm


def test_attention_is_bidirectional() -> None:
    torch.manual_seed(0)
    llm = build_llm(TINY).eval()
    x = torch.randn(1, 6, 64)
    changed = x.clone()
    changed[:, -1] += 1.0
    with torch.no_grad():
        a, b = run_llm(llm, x, None), run_llm(llm, changed, None)
        masked = run_llm(llm, changed, torch.ones(1, 6, dtype=torch.bool))
    assert not torch.allclose(a[:, 0], b[:, 0])  # the first token sees the last
    torch.testing.assert_close(b, masked)


def test_left_padding_does_not_change_outputs() -> None:
    torch.manual_seed(0)
    llm = build_llm(TINY).eval()
    x = torch.randn(1, 5, 64)
    padded = torch.cat([torch.randn(1, 3, 64), x], dim=1)
    mask = torch.tensor([[False] * 3 + [True] * 5])
    with torch.no_grad():
        alone = run_llm(llm, x, None)
        in_batch = run_llm(llm, padded, mask)
    torch.testing.assert_close(in_batch[:, 3:], alone, rtol=1e-5, atol=1e-5)


def test_llama_loads_from_a_causal_lm_directory(tmp_path: Path) -> None:
    torch.manual_seed(2)
    source = LlamaForCausalLM(LlamaConfig(**TINY.hf_config))
    source.save_pretrained(tmp_path / "llama")
    llm = build_llm(LlmConfig(pretrained=str(tmp_path / "llama")))
    torch.testing.assert_close(llm.layers[1].mlp.down_proj.weight,
                               source.model.layers[1].mlp.down_proj.weight)
    assert llm.config.is_causal is False
