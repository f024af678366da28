"""Presets, validation and the strict JSON round trip of the model config."""
from __future__ import annotations

import dataclasses
import json

import pytest

from audio_vla_core.cli.main import main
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


def _tiny_data() -> dict:
    """The tiny preset as ``config.json`` holds it (lists, not tuples)."""
    return json.loads(json.dumps(preset("tiny").to_dict()))


def test_unknown_nested_key_is_named() -> None:
    data = _tiny_data()
    data["audio"]["head"]["nfft"] = 512
    with pytest.raises(ConfigError, match=r"^model\.audio\.head: unknown key 'nfft' "
                                          r"\(did you mean 'n_fft'\?\)$"):
        ModelConfig.from_dict(data)


def _set(data: dict, path: str, value) -> None:
    *parents, last = path.split(".")
    for key in parents:
        data = data[int(key)] if isinstance(data, list) else data[key]
    data[int(last) if isinstance(data, list) else last] = value


@pytest.mark.parametrize(("path", "value", "message"), [
    ("llm.hf_config.hidden_size", "4096",
     r'model\.llm: hf_config\.hidden_size must be an integer, got "4096"'),
    ("llm.hf_config.num_hidden_layers", True,
     r"model\.llm: hf_config\.num_hidden_layers must be an integer, got true"),
    ("llm.hf_config.vocab_size", 10**400,
     r"model\.llm: hf_config\.vocab_size must be <= 9223372036854775807, got 1000"),
    ("llm.hf_config.rms_norm_eps", float("nan"),
     r"model\.llm: hf_config\.rms_norm_eps must be a finite number, got NaN"),
    ("llm.hf_config.hidden_sise", 64,
     r"model\.llm: hf_config of llama: unknown key 'hidden_sise' \(did you mean 'hidden_size'\?\)"),
    ("llm.hf_config.num_attention_heads", 3,
     r"hidden_size 64 is not a multiple of num_attention_heads 3"),
    ("llm.hf_config.num_key_value_heads", 3,
     r"num_attention_heads 4 is not a multiple of num_key_value_heads 3"),
    ("llm.hf_config.bos_token_id", 512, r"bos_token_id 512 is outside vocab_size 512"),
    ("llm.lora", [], r"model\.llm: lora must be an object or null, got \[\]"),
    ("llm.lora.r", -1, r"model\.llm\.lora: r must be >= 1, got -1"),
    ("llm.lora.dropout", 1, r"model\.llm\.lora: dropout must be < 1, got 1"),
    ("llm.prompt", "{x}: {instruction}", r"prompt '\{x\}: \{instruction\}' has braces other"),
    ("llm.max_language_tokens", 0, r"model\.llm: max_language_tokens must be >= 1, got 0"),
    ("vision", [], r"model: vision must be an object, got \[\]"),
    ("vision.patch_size", 0, r"model\.vision: patch_size must be >= 1, got 0"),
    ("vision.cameras", ["wrist", "wrist"], r"cameras must be distinct non-empty names"),
    ("vision.lora.target_modules", "((", r"target_modules '\(\(' is not a valid regex"),
    ("vision.towers.1", 5, r"model\.vision: towers\[1\] must be an object, got 5"),
    ("vision.towers.0.family", "clip", r"unknown vision tower family 'clip'; known: dinov2"),
    ("vision.towers.0.std", [0.5, 0, 0.5], r"model\.vision\.towers\[0\]: std\[1\] must be > 0"),
    ("vision.towers.0.mean", [0.5, 0.5], r"mean must be a list of 3 finite numbers, got"),
    ("vision.towers.0.feature_layer", -4, r"feature_layer -4 is deeper than the 3 blocks"),
    ("vision.towers.1.hf_config.image_size", 224,
     r"towers\[1\]\.hf_config\.image_size 224 is not image_size 112"),
    ("audio.head", None, r"model\.audio: head must be an object, got null"),
    ("audio.head.blocks", [1, 1, 0, 1], r"model\.audio\.head: blocks\[2\] must be >= 1, got 0"),
    ("audio.head.width_per_group", 1, r"planes 8 x width_per_group 1 is under 64"),
    ("audio.channels", 1.0, r"model\.audio: channels must be an integer, got 1\.0"),
    ("chunk_size", "25", r'model: chunk_size must be an integer, got "25"'),
    ("vision_only", 1, r"model: vision_only must be true or false, got 1"),
    ("name", "", r"model: name must not be empty"),
])
def test_wrong_values_are_named(path: str, value, message: str) -> None:
    data = _tiny_data()
    _set(data, path, value)
    with pytest.raises(ConfigError, match=message):
        ModelConfig.from_dict(data)


@pytest.mark.parametrize("data", [[], 7, "tiny", None])
def test_a_config_is_an_object(data) -> None:
    with pytest.raises(ConfigError, match=r"^model must be an object, got "):
        ModelConfig.from_dict(data)


def test_an_empty_section_names_its_missing_keys() -> None:
    data = _tiny_data()
    data["llm"] = {}
    with pytest.raises(ConfigError, match=r"^model\.llm: missing keys hf_config, pretrained, "
                                          r"tokenizer, lora, train_base, max_language_tokens"):
        ModelConfig.from_dict(data)


@pytest.mark.parametrize("component", ["llm", "tower"])
def test_no_default_size_model_is_built_without_sizes(component: str) -> None:
    """transformers' defaults (a 7 B Llama-2, a ViT-B) never stand in for missing sizes."""
    data = _tiny_data()
    section = data["llm"] if component == "llm" else data["vision"]["towers"][0]
    section["hf_config"] = {}
    with pytest.raises(ConfigError, match=r"hf_config of (llama|dinov2) lacks hidden_size, "):
        ModelConfig.from_dict(data)


def test_only_pretrained_components_need_no_sizes() -> None:
    assert LlmConfig(pretrained="models/llama").hf_config == {}
    with pytest.raises(ConfigError, match="unless pretrained names a local model"):
        LlmConfig()


def test_integers_stand_for_floats() -> None:
    data = _tiny_data()
    data["llm"]["hf_config"]["rms_norm_eps"] = 1
    data["llm"]["lora"]["dropout"] = 0
    config = ModelConfig.from_dict(data)
    assert isinstance(config.llm.hf_config["rms_norm_eps"], float)  # transformers needs a float
    assert ModelConfig.from_dict(config.to_dict()) == config


def test_from_dict_does_not_share_the_callers_dicts() -> None:
    data = _tiny_data()
    config = ModelConfig.from_dict(data)
    data["llm"]["hf_config"]["hidden_size"] = 8
    assert config.llm.hf_config["hidden_size"] == 64


def test_unknown_preset_lists_the_known_ones() -> None:
    with pytest.raises(ConfigError, match="known: paper, tiny"):
        preset("huge")


def test_ablation_overrides() -> None:
    assert preset("tiny", vision_only=True).audio_tokens == 0
    with pytest.raises(ConfigError, match="unexpected keyword"):
        preset("tiny", audio_lor=False)
    with pytest.raises(ConfigError, match="vision_only must be true or false, got 1"):
        preset("tiny", vision_only=1)


@pytest.mark.parametrize(("build", "message"), [
    (lambda: LoraSpec(r=0), "r must be >= 1, got 0"),
    (lambda: AudioConfig(lora=LoraSpec(r=20)), "multiple of the trunk's groups 32"),
    (lambda: LlmConfig(prompt="do it"), "must contain"),
    (lambda: dataclasses.replace(preset("tiny"), chunk_size=0), "chunk_size must be >= 1"),
])
def test_invalid_values_are_config_errors(build, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        build()


def test_model_info_refuses_bad_counts_in_one_line(capsys) -> None:
    assert main(["model", "info", "--preset", "tiny", "--batch-size", "0"]) == 2
    assert capsys.readouterr().err == ("audio-vla model: error: --language-tokens and "
                                       "--batch-size must be >= 1\n")
