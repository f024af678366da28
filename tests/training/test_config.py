"""Training configs: strict YAML, command-line overrides, and the model each one builds."""

from __future__ import annotations

from pathlib import Path

import pytest

from audio_vla_core.errors import ConfigError
from audio_vla_core.training.config import (
    TrainConfig,
    config_from_dict,
    load_config,
    parse_assignments,
    save_config,
)

CONFIGS = Path(__file__).parents[2] / "configs" / "train"


def test_yaml_and_overrides(tmp_path):
    path = tmp_path / "run.yaml"
    path.write_text("preset: tiny\ndata: [bags/pick]\nsteps: 100\nlr: 3.0e-4\n")
    config = load_config(path, parse_assignments(["steps=30", "data=bags/**"]))
    assert config.steps == 30 and config.lr == 3e-4 and config.data == ("bags/**",)
    assert config.batch_size == 8 and config.ablation == "none"


@pytest.mark.parametrize(("data", "message"), [
    ({"bach_size": 8}, "unknown key 'bach_size' \\(did you mean 'batch_size'\\?\\)"),
    ({"steps": "many"}, 'steps must be an integer, got "many"'),
    ({"steps": 3.0}, "steps must be an integer, got 3.0"),
    ({"steps": 10**30}, "steps must be <= 9223372036854775807, got 10+$"),
    ({"lr": True}, "lr must be a finite number, got true"),
    ({"lr": float("inf")}, "lr must be a finite number, got Infinity"),
    ({"lr": 0}, "lr must be > 0, got 0"),
    ({"min_lr": 1.0}, "min_lr 1.0 exceeds lr 0.0001"),
    ({"weight_decay": float("nan")}, "weight_decay must be a finite number, got NaN"),
    ({"grad_clip": -1}, "grad_clip must be >= 0, got -1"),
    ({"val_fraction": 1}, "val_fraction must be < 1, got 1"),
    ({"lora_rank": 0}, "lora_rank must be >= 1, got 0"),
    ({"val_samples": "all"}, 'val_samples must be an integer or null, got "all"'),
    ({"seed": -1}, "seed must be >= 0, got -1"),
    ({"augment": "yes please"}, 'augment must be true or false, got "yes please"'),
    ({"device": "gpu"}, "device must be auto, cpu, cuda or cuda:N, got 'gpu'"),
    ({"data": [["a"]]}, 'data\\[0\\] must be a string, got \\["a"\\]'),
    ({"data": [""]}, "data\\[0\\] must not be empty"),
    ({"out": ""}, "out must not be empty"),
    ({"preset": "huge"}, "unknown model preset 'huge'; known: paper, tiny"),
    ({"ablation": "no_vision"}, "unknown ablation 'no_vision'"),
    ({"pretrained": {"clip": "/x"}}, "pretrained: unknown component\\(s\\) clip"),
    ({"pretrained": {"llm": 5}},
     'pretrained must be a mapping of names to strings, got \\{"llm": 5\\}'),
    ({"batch_size": 0}, "batch_size must be >= 1"),
])
def test_mistakes_are_one_clear_error(data, message):
    with pytest.raises(ConfigError, match="^run.yaml: " + message):
        config_from_dict({"data": ["bags"], **data}, "run.yaml")


@pytest.mark.parametrize(("text", "message"), [
    (b"steps: [1\n", r"^{path}: not valid YAML: while parsing a flow sequence"),
    (b"steps: " + b"1" * 5000, r"^{path}: not valid YAML: Exceeds the limit"),
    (b"steps: \xff\xfe\n", r"^{path} is not UTF-8 text \(byte 7\)$"),
    (b"[" * 1000, r"^{path}: nests too deeply$"),
    (b"- steps\n", r"^{path}: a train config is a mapping of keys to values$"),
])
def test_unreadable_files_are_one_clear_error(tmp_path, text, message):
    path = tmp_path / "run.yaml"
    path.write_bytes(text)
    with pytest.raises(ConfigError, match=message.format(path=path)) as error:
        load_config(path, {})
    assert "\n" not in str(error.value)


def test_bad_assignments_are_one_clear_error():
    with pytest.raises(ConfigError, match=r"^--set 'data=\[a': not valid YAML: while parsing"):
        parse_assignments(["data=[a"])
    with pytest.raises(ConfigError, match="^command line: steps must be >= 1, got 0"):
        load_config(None, {"data": "bags", **parse_assignments(["steps=0"])})


def test_integers_stand_for_floats_and_survive_a_save(tmp_path):
    config = config_from_dict({"data": "bags", "lr": 1, "grad_clip": 0}, "x")
    save_config(config, tmp_path / "saved.yaml")
    assert load_config(tmp_path / "saved.yaml", {}) == config


def test_data_is_required():
    with pytest.raises(ConfigError, match="needs data"):
        TrainConfig()


def test_ablations_lora_rank_and_pretrained_paths_reach_the_model():
    config = config_from_dict({"data": ["b"], "preset": "tiny", "ablation": "no_audio_lora",
                               "lora_rank": 8, "pretrained": {"siglip": "/w/siglip"}}, "x")
    model = config.model_config()
    assert not model.audio_lora and not model.vision_only
    assert model.llm.lora.r == model.vision.lora.r == model.audio.lora.r == 8
    towers = {t.family: t.pretrained for t in model.vision.towers}
    assert towers == {"dinov2": None, "siglip": "/w/siglip"}
    assert config_from_dict({"data": ["b"], "ablation": "vision_only"}, "x").model_config(
        ).vision_only


def test_train_backbone_reaches_the_model():
    assert config_from_dict({"data": ["b"], "train_backbone": True}, "x").model_config(
        ).llm.train_base
    assert not config_from_dict({"data": ["b"]}, "x").model_config().llm.train_base


def test_an_invalid_audio_lora_rank_names_the_constraint():
    with pytest.raises(ConfigError, match="multiple of the trunk's groups"):
        config_from_dict({"data": ["b"], "preset": "paper", "lora_rank": 16}, "x").model_config()


@pytest.mark.parametrize("path", sorted(CONFIGS.glob("*.yaml")), ids=lambda p: p.name)
def test_shipped_configs_load(path):
    config = load_config(path, {})
    assert config.model_config().name == config.preset
