"""Presets, validation and the strict JSON round trip of the model config."""
from __future__ import annotations

import dataclasses
import json

import pytest

from audio_vla_core.errors import ConfigError
from audio_vla_core.model.config import (
    PRESETS,
    AudioConfig,
    LlmConfig,
    LoraSpec,
    ModelConfig,
    preset,
)


def test_paper_preset_has_the_papers_sizes() -> None:
    c = preset("paper")
    assert (c.chunk_size, c.action_dim, c.proprio_dim) == (25, 7, 7)
    assert c.vision.tokens_per_image == 256 and c.vision.cameras == ("third_person", "wrist")
    assert [t.family for t in c.vision.towers] == ["dinov2", "siglip"]
    assert c.vision.towers[0].hf_config["hidden_size"] == 1024  # ViT-L/14
    assert c.vision.towers[1].hf_config["hidden_size"] == 1152  # so400m/14
    assert c.llm.hf_config["hidden_size"] == 4096 and c.llm.hf_config["num_hidden_layers"] == 32
    head = c.audio.head
    assert (head.n_fft, head.bins, head.hop_length, head.win_length) == (2048, 1025, 256, 1024)
    assert (head.blocks, head.groups, head.width_per_group, head.embed_dim) == (
        (3, 4, 6, 3), 32, 4, 1024)
    assert c.llm.lora == LoraSpec(r=32, alpha=16)
    assert c.non_language_tokens() == 2 * 256 + 2 + 1 + 25 * 7


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_json_round_trip(name: str) -> None:
    config = preset(name)
    assert ModelConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config


def test_unknown_nested_key_is_named() -> None:
    data = preset("tiny").to_dict()
    data["audio"]["head"]["nfft"] = 512
    with pytest.raises(ConfigError, match=r"model\.audio\.head: unknown key\(s\) nfft"):
        ModelConfig.from_dict(data)


def test_unknown_preset_lists_the_known_ones() -> None:
    with pytest.raises(ConfigError, match="known: paper, tiny"):
        preset("huge")


def test_ablation_overrides() -> None:
    assert preset("tiny", vision_only=True).audio_tokens == 0
    with pytest.raises(ConfigError, match="unexpected keyword"):
        preset("tiny", audio_lor=False)


@pytest.mark.parametrize(("build", "message"), [
    (lambda: LoraSpec(r=0), "rank must be >= 1"),
    (lambda: AudioConfig(lora=LoraSpec(r=20)), "multiple of the trunk's groups 32"),
    (lambda: LlmConfig(prompt="do it"), "must contain"),
    (lambda: dataclasses.replace(preset("tiny"), chunk_size=0), "chunk_size must be >= 1"),
])
def test_invalid_values_are_config_errors(build, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        build()
