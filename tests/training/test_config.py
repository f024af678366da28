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
    ({"steps": "many"}, "steps = 'many' is not a valid int"),
    ({"lr": True}, "lr = True is not a valid float"),
    ({"preset": "huge"}, "unknown model preset 'huge'; known: paper, tiny"),
    ({"ablation": "no_vision"}, "unknown ablation 'no_vision'"),
    ({"pretrained": {"clip": "/x"}}, "unknown component\\(s\\) clip"),
    ({"batch_size": 0}, "batch_size must be >= 1"),
])
def test_mistakes_are_one_clear_error(data, message):
    with pytest.raises(ConfigError, match=message):
        config_from_dict({"data": ["bags"], **data}, "run.yaml")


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
