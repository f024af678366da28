"""Property tests: whatever a checkpoint's ``config.json`` holds, reading it either gives a config
that survives its own JSON round trip or is one documented error line (ConfigError from
``ModelConfig.from_dict``, CheckpointError from ``read_config``). Configs only: no model is
built here."""

from __future__ import annotations

import copy
import dataclasses
import json
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from audio_vla_core.errors import ConfigError
from audio_vla_core.model.checkpoint import CONFIG_FILE, FORMAT, VERSION, WEIGHTS_FILE, read_config
from audio_vla_core.model.config import PRESETS, LoraSpec, ModelConfig, preset
from audio_vla_core.model.errors import CheckpointError

VALID = {name: json.loads(json.dumps(preset(name).to_dict())) for name in PRESETS}


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every position in a JSON tree, containers included."""
    found = [prefix] if prefix else []
    items = node.items() if isinstance(node, dict) else enumerate(node) \
        if isinstance(node, list) else ()
    for key, child in items:
        found += _paths(child, (*prefix, key))
    return found


def _at(node: Any, path: tuple) -> Any:
    for key in path:
        node = node[key]
    return node


PATHS = {name: _paths(data) for name, data in VALID.items()}
DICTS = {name: [p for p in [(), *PATHS[name]] if isinstance(_at(VALID[name], p), dict)]
         for name in PRESETS}

# Values of every JSON kind, and the numbers that break code: negative, zero, huge, non-finite.
LEAVES = st.one_of(
    st.none(), st.booleans(), st.text(max_size=6),
    st.integers(-3, 3), st.sampled_from([-(2**63), 2**63, 10**30, 10**400, 4096, 64]),
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.5, 1.0, -0.0, 1e-300]),
    st.lists(st.integers(-2, 2), max_size=4), st.lists(st.text(max_size=3), max_size=2),
    st.dictionaries(st.text(max_size=4), st.integers(-2, 2), max_size=2),
)


@st.composite
def mutated(draw) -> dict:
    """A shipped preset's config with one leaf replaced, one key deleted or one key added."""
    name = draw(st.sampled_from(sorted(PRESETS)))
    data = copy.deepcopy(VALID[name])
    action = draw(st.sampled_from(["replace", "delete", "add"]))
    if action == "add":
        target = _at(data, draw(st.sampled_from(DICTS[name])))
        target[draw(st.text(max_size=12))] = draw(LEAVES)
        return data
    path = draw(st.sampled_from(PATHS[name]))
    parent = _at(data, path[:-1])
    if action == "delete":
        del parent[path[-1]]
    else:
        parent[path[-1]] = draw(LEAVES)
    return data


def _survives_round_trip(config: ModelConfig) -> None:
    assert ModelConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config


@settings(max_examples=120)
@given(mutated())
def test_from_dict_returns_a_round_tripping_config_or_a_config_error(data: dict) -> None:
    try:
        config = ModelConfig.from_dict(data)
    except ConfigError as e:
        assert type(e) is ConfigError and str(e).startswith("model") and "\n" not in str(e)
        return
    _survives_round_trip(config)


@pytest.fixture(scope="module")
def checkpoint_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A checkpoint directory whose config.json each example rewrites (weights never read)."""
    path = tmp_path_factory.mktemp("config-properties")
    (path / WEIGHTS_FILE).write_bytes(b"")
    return path


def _read_or_refuse(path: Path) -> ModelConfig | None:
    try:
        return read_config(path)
    except CheckpointError as e:
        message = str(e)
        assert type(e) is CheckpointError and "\n" not in message
        assert message.startswith(str(path / CONFIG_FILE)), message
        return None


@settings(max_examples=120)
@given(mutated())
def test_read_config_of_a_mutated_config_json(checkpoint_dir: Path, data: dict) -> None:
    meta = {"format": FORMAT, "version": VERSION, "model": data}
    (checkpoint_dir / CONFIG_FILE).write_text(json.dumps(meta))
    config = _read_or_refuse(checkpoint_dir)
    if config is not None:
        _survives_round_trip(config)


SOUND_FILE = json.dumps({"format": FORMAT, "version": VERSION, "model": VALID["tiny"]},
                        indent=2).encode()


@settings(max_examples=100)
@given(st.data())
def test_read_config_of_damaged_bytes(checkpoint_dir: Path, data: st.DataObject) -> None:
    """Truncated, bit-flipped or spliced config.json files."""
    raw = bytearray(SOUND_FILE)
    kind = data.draw(st.sampled_from(["truncate", "flip", "splice"]))
    if kind == "truncate":
        raw = raw[: data.draw(st.integers(0, len(raw)))]
    elif kind == "flip":
        for _ in range(data.draw(st.integers(1, 4))):
            raw[data.draw(st.integers(0, len(raw) - 1))] = data.draw(st.integers(0, 255))
    else:
        at = data.draw(st.integers(0, len(raw)))
        raw[at:at] = data.draw(st.binary(min_size=1, max_size=8))
    (checkpoint_dir / CONFIG_FILE).write_bytes(bytes(raw))
    config = _read_or_refuse(checkpoint_dir)
    if config is not None:
        _survives_round_trip(config)


@st.composite
def valid_configs(draw) -> ModelConfig:
    """The tiny preset with sizes, flags and names drawn within their documented ranges."""
    tiny = preset("tiny")
    kv_heads = draw(st.integers(1, 4))
    heads = kv_heads * draw(st.integers(1, 3))
    vocab = draw(st.integers(3, 2**20))
    llm_sizes = dict(
        hidden_size=heads * 2 * draw(st.integers(1, 16)), num_attention_heads=heads,
        num_key_value_heads=kv_heads, intermediate_size=draw(st.integers(1, 512)),
        num_hidden_layers=draw(st.integers(1, 4)), vocab_size=vocab,
        bos_token_id=draw(st.integers(0, vocab - 1)), eos_token_id=draw(st.integers(0, vocab - 1)),
        rms_norm_eps=draw(st.floats(1e-12, 1e-2)),
    )
    lora = st.builds(LoraSpec, r=st.integers(1, 64), alpha=st.integers(1, 64),
                     dropout=st.floats(0.0, 0.99))
    groups = tiny.audio.head.groups
    audio_lora = dataclasses.replace(tiny.audio.lora, r=groups * draw(st.integers(1, 8)))
    patch = draw(st.sampled_from([7, 14, 16]))
    image = patch * draw(st.integers(1, 16))
    towers = tuple(dataclasses.replace(
        t, hf_config={**t.hf_config, "patch_size": patch, "image_size": image},
        feature_layer=draw(st.integers(-3, -1))) for t in tiny.vision.towers)
    cameras = draw(st.lists(st.text(min_size=1, max_size=8).filter(str.strip), min_size=1,
                            max_size=3, unique=True))
    return dataclasses.replace(
        tiny,
        name=draw(st.text(min_size=1, max_size=10).filter(str.strip)),
        vision=dataclasses.replace(tiny.vision, towers=towers, cameras=tuple(cameras),
                                   image_size=image, patch_size=patch,
                                   lora=draw(st.none() | lora)),
        audio=dataclasses.replace(tiny.audio, lora=audio_lora, channels=draw(st.integers(1, 8)),
                                  samples=draw(st.integers(1, 10**6))),
        llm=dataclasses.replace(tiny.llm, hf_config=llm_sizes, lora=draw(st.none() | lora),
                                train_base=draw(st.booleans()),
                                max_language_tokens=draw(st.integers(1, 4096))),
        chunk_size=draw(st.integers(1, 100)), action_dim=draw(st.integers(1, 16)),
        proprio_dim=draw(st.integers(1, 16)), vision_only=draw(st.booleans()),
        audio_lora=draw(st.booleans()),
    )


@settings(max_examples=60)
@given(valid_configs())
def test_valid_configs_round_trip(config: ModelConfig) -> None:
    _survives_round_trip(config)
