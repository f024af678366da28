"""Checkpoints: safetensors + JSON round trips, BatchNorm statistics, pickles refused,
mismatches named, frozen pretrained weights left to their local files, and damaged files
reported as one-line CheckpointErrors naming the file."""
from __future__ import annotations

import dataclasses
import json
import shutil
import struct
from collections.abc import Callable
from pathlib import Path

import pytest
import torch
from safetensors.torch import load_file, save_file
from transformers import Dinov2Config, Dinov2Model, LlamaConfig, LlamaForCausalLM

from audio_vla_core.cli.main import main
from audio_vla_core.model.audio import ESResNeXtFBSP
from audio_vla_core.model.checkpoint import (
    WEIGHTS_FILE,
    load_checkpoint,
    load_weights,
    read_config,
    save_checkpoint,
)
from audio_vla_core.model.config import ModelConfig, preset
from audio_vla_core.model.errors import CheckpointError
from audio_vla_core.model.modeling import AudioVlaModel
from audio_vla_core.model.observation import collate
from support.checkpoints import tiny_checkpoint

CPU = torch.device("cpu")


@pytest.fixture
def inputs(make_observation, tokenizer):
    observations = [make_observation(i, text) for i, text in
                    enumerate(("pick up the red cup", "pour water", "wipe the table"))]
    return collate(observations, preset("tiny"), tokenizer, CPU)


def _trained(make_model, inputs, config: ModelConfig | None = None) -> AudioVlaModel:
    """A model after a few steps: adapters moved off zero, BatchNorm statistics updated."""
    model = make_model(config).train()
    optimizer = torch.optim.AdamW([p for p in model.parameters() if p.requires_grad], lr=1e-2)
    for _ in range(3):
        optimizer.zero_grad()
        model.loss(inputs, torch.zeros(3, 25, 7)).backward()
        optimizer.step()
    return model.eval()


def _actions(model: AudioVlaModel, inputs) -> torch.Tensor:
    with torch.no_grad():
        return model.eval()(inputs)


def test_round_trip_gives_identical_actions(tmp_path: Path, make_model, inputs,
                                            tokenizer) -> None:
    model = _trained(make_model, inputs)
    save_checkpoint(model, tmp_path / "ckpt", tokenizer=tokenizer)
    loaded, loaded_tokenizer = load_checkpoint(tmp_path / "ckpt")
    assert torch.equal(_actions(loaded, inputs), _actions(model, inputs))
    assert loaded.config == model.config
    assert loaded_tokenizer("pour water")["input_ids"] == tokenizer("pour water")["input_ids"]
    meta = json.loads((tmp_path / "ckpt" / "config.json").read_text())
    assert meta["format"] == "audio-vla-checkpoint" and meta["model"]["name"] == "tiny"


def test_batchnorm_statistics_travel_in_the_checkpoint(tmp_path: Path, make_model,
                                                       inputs) -> None:
    model = _trained(make_model, inputs)
    save_checkpoint(model, tmp_path / "ckpt")
    stored = load_file(tmp_path / "ckpt" / WEIGHTS_FILE)
    stats = [k for k in stored if k.startswith("audio.") and "running_" in k]
    assert "audio.layer1.0.bn1.running_mean" in stats and "audio.att5.bn.running_var" in stats
    assert torch.equal(stored["audio.bn1.running_var"], model.audio.bn1.running_var)
    assert not torch.allclose(model.audio.bn1.running_var, torch.ones_like(
        model.audio.bn1.running_var)), "training moved the statistics"
    assert {"normalizer.action_min", "normalizer.proprio_max"} <= set(stored)
    # Forgetting them (fresh statistics) would change the actions.
    forgotten = make_model(seed=5)
    load_weights(forgotten, tmp_path / "ckpt")
    for module in forgotten.audio.modules():
        if isinstance(module, torch.nn.BatchNorm2d):
            module.reset_running_stats()
    assert not torch.allclose(_actions(forgotten, inputs), _actions(model, inputs), atol=1e-4)


def test_missing_tensors_are_named(tmp_path: Path, make_model) -> None:
    save_checkpoint(make_model(), tmp_path / "ckpt")
    tensors = load_file(tmp_path / "ckpt" / WEIGHTS_FILE)
    del tensors["audio.layer2.0.bn3.running_mean"]
    save_file(tensors, tmp_path / "ckpt" / WEIGHTS_FILE)
    with pytest.raises(CheckpointError, match=r"1 missing \(audio\.layer2\.0\.bn3\.running_mean"):
        load_weights(make_model(), tmp_path / "ckpt")


def test_preset_mismatch_names_the_tensors(tmp_path: Path, make_model) -> None:
    save_checkpoint(make_model(), tmp_path / "tiny")
    with torch.device("meta"):
        paper = AudioVlaModel(preset("paper"))
    with pytest.raises(CheckpointError) as error:
        load_weights(paper, tmp_path / "tiny")
    message = str(error.value)
    assert "preset 'tiny') loaded into preset 'paper'" in message
    assert "action_queries.weight: file [175, 64] vs model [175, 4096]" in message
    assert "missing (" in message and "with other shapes (" in message


def test_vision_only_checkpoint_does_not_fit_the_full_model(tmp_path: Path, make_model) -> None:
    save_checkpoint(make_model(preset("tiny", vision_only=True)), tmp_path / "ckpt")
    with pytest.raises(CheckpointError, match=r"missing \(audio\.att1\.bn\.bias"):
        load_weights(make_model(), tmp_path / "ckpt")


def _pickle_file(path: Path) -> Path:
    torch.save({"weight": torch.zeros(2)}, path)
    return path


@pytest.mark.parametrize("layout", ["file", "directory", "disguised"])
def test_pickles_are_refused(tmp_path: Path, make_model, layout: str) -> None:
    save_checkpoint(make_model(), tmp_path / "ckpt")
    if layout == "file":
        target = _pickle_file(tmp_path / "policy.pt")
    elif layout == "directory":
        target = tmp_path / "hf"
        target.mkdir()
        _pickle_file(target / "pytorch_model.bin")
    else:
        target = tmp_path / "ckpt"
        _pickle_file(target / WEIGHTS_FILE)
    with pytest.raises(CheckpointError, match="refusing to load .* pickle"):
        load_weights(make_model(), target)


def test_existing_checkpoint_is_kept_unless_overwrite(tmp_path: Path, make_model) -> None:
    save_checkpoint(make_model(), tmp_path / "ckpt")
    with pytest.raises(CheckpointError, match="not empty"):
        save_checkpoint(make_model(), tmp_path / "ckpt")
    save_checkpoint(make_model(seed=1), tmp_path / "ckpt", overwrite=True)
    assert read_config(tmp_path / "ckpt").name == "tiny"


@pytest.fixture
def pretrained_config(tmp_path: Path) -> ModelConfig:
    """The tiny preset with every base model loaded from a local directory or file."""
    tiny = preset("tiny")
    torch.manual_seed(3)
    dino = tiny.vision.towers[0]
    Dinov2Model(Dinov2Config(**dino.hf_config)).save_pretrained(tmp_path / "dinov2")
    LlamaForCausalLM(LlamaConfig(**tiny.llm.hf_config)).save_pretrained(tmp_path / "llama")
    audio = dict(ESResNeXtFBSP(tiny.audio.head).state_dict())
    audio["window"] = torch.ones(1654)
    audio["fbsp.bias"] = torch.empty(0)
    torch.save({f"audio.{k}": v for k, v in audio.items()}, tmp_path / "audioclip.pt")
    towers = (dataclasses.replace(dino, pretrained=str(tmp_path / "dinov2")), tiny.vision.towers[1])
    return dataclasses.replace(
        tiny,
        vision=dataclasses.replace(tiny.vision, towers=towers),
        llm=dataclasses.replace(tiny.llm, pretrained=str(tmp_path / "llama")),
        audio=dataclasses.replace(tiny.audio, pretrained=str(tmp_path / "audioclip.pt")),
    )


def test_frozen_pretrained_weights_stay_in_their_files(tmp_path: Path, make_model, inputs,
                                                       tokenizer, pretrained_config) -> None:
    model = _trained(make_model, inputs, pretrained_config)
    save_checkpoint(model, tmp_path / "ckpt", tokenizer=tokenizer)
    stored = set(load_file(tmp_path / "ckpt" / WEIGHTS_FILE))
    assert "llm.layers.0.self_attn.q_proj.base_layer.weight" not in stored
    assert "llm.layers.0.self_attn.q_proj.lora_A.default.weight" in stored
    assert "audio.layer1.0.conv1.base_layer.weight" not in stored
    assert "audio.layer1.0.bn1.running_mean" in stored  # statistics always travel
    assert not any(k.startswith("vision.towers.0.") and "lora_" not in k for k in stored)
    assert any(k.startswith("vision.towers.1.embeddings.") for k in stored)  # built from config
    loaded, _ = load_checkpoint(tmp_path / "ckpt")
    assert torch.equal(_actions(loaded, inputs), _actions(model, inputs))


@pytest.fixture(scope="module")
def sound_checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tiny_checkpoint(tmp_path_factory.mktemp("sound") / "ckpt")


def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _length_prefix(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(struct.pack("<Q", 2**63) + data[8:])


def _header_json(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[9:13] = b"\x00]]]"
    path.write_bytes(bytes(data))


def _offsets(path: Path) -> None:
    data = path.read_bytes()
    length = struct.unpack("<Q", data[:8])[0]
    header = json.loads(data[8:8 + length])
    name = next(k for k in header if k != "__metadata__")
    header[name]["data_offsets"][1] += 10**9
    text = json.dumps(header).encode()
    path.write_bytes(struct.pack("<Q", len(text)) + text + data[8 + length:])


def _json(value) -> Callable[[Path], None]:
    return lambda path: path.write_text(json.dumps(value))


def _model_value(key: str, value) -> Callable[[Path], None]:
    def change(path: Path) -> None:
        meta = json.loads(path.read_text())
        section, _, leaf = key.rpartition(".")
        target = meta["model"]
        for part in filter(None, section.split(".")):
            target = target[part]
        target[leaf] = value
        path.write_text(json.dumps(meta))
    return change


@pytest.mark.parametrize(("file", "damage", "message"), [
    (WEIGHTS_FILE, _truncate, "model.safetensors is a damaged safetensors file "
                              r"\(SafetensorError: .*incomplete metadata"),
    (WEIGHTS_FILE, _length_prefix, r"model.safetensors is neither a safetensors file"),
    (WEIGHTS_FILE, _header_json, r"model.safetensors is a damaged safetensors file"),
    (WEIGHTS_FILE, _offsets, r"model.safetensors is a damaged safetensors file"),
    (WEIGHTS_FILE, lambda p: p.write_bytes(b""), r"model.safetensors is empty \(0 bytes\)$"),
    ("config.json", lambda p: p.write_bytes(b'{"format": "\xff"}'),
     r"config.json is not UTF-8 text \(byte 12\)$"),
    ("config.json", lambda p: p.write_text('{"format": '), r"config.json is not valid JSON "
                                                           r"\(JSONDecodeError: Expecting value"),
    ("config.json", lambda p: p.write_text("[" * 100_000), r"config.json nests too deeply"),
    ("config.json", _json([1, 2]), r"config.json is not an Audio-VLA checkpoint config "
                                   r'\(an object with "format": "audio-vla-checkpoint"\), got'),
    ("config.json", _json(7), r"config.json is not an Audio-VLA checkpoint config .*, got 7$"),
    ("config.json", _json({"format": "audio-vla-checkpoint", "version": True}),
     r"config.json: format version true, this code reads version 1$"),
    ("config.json", _model_value("llm.hf_config.hidden_size", "4096"),
     r'config.json: model.llm: hf_config.hidden_size must be an integer, got "4096"$'),
    ("config.json", _model_value("llm", {}), r"config.json: model.llm: missing keys hf_config, "),
    ("config.json", _model_value("llm.pretrained", "/nowhere/llama"),
     r"config.json: cannot build the model it describes \(OSError: "),
    ("tokenizer/tokenizer_config.json", Path.unlink,
     r"no tokenizer in .*tokenizer \(expected tokenizer_config.json\)$"),
    ("tokenizer/tokenizer.json", Path.unlink, r"tokenizer .* is damaged or incomplete "
                                              r"\(ValueError: Couldn't instantiate"),
    ("tokenizer/tokenizer.json", lambda p: p.write_bytes(b"\xff" * 9),
     r"tokenizer .* is damaged or incomplete \(UnicodeDecodeError: "),
])
def test_damaged_checkpoints_are_one_line_errors(tmp_path: Path, sound_checkpoint: Path,
                                                 file: str, damage, message: str) -> None:
    ckpt = Path(shutil.copytree(sound_checkpoint, tmp_path / "ckpt"))
    damage(ckpt / file)
    with pytest.raises(CheckpointError, match=message) as error:
        load_checkpoint(ckpt)
    assert "\n" not in str(error.value)
    assert str(ckpt) in str(error.value)


def test_replay_evaluate_reports_a_damaged_checkpoint_in_one_line(
        tmp_path: Path, sound_checkpoint: Path, capsys) -> None:
    ckpt = Path(shutil.copytree(sound_checkpoint, tmp_path / "ckpt"))
    _truncate(ckpt / WEIGHTS_FILE)
    (tmp_path / "bag").mkdir()
    code = main(["replay", str(tmp_path / "bag"), "--evaluate", str(ckpt)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("audio-vla replay: error: ") and "damaged safetensors" in err
    assert err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize(("device", "message"), [
    ("gpu", "--device must be cpu, cuda or cuda:N, got 'gpu'"),
    ("cuda:7", "--device cuda:7: this machine has"),
])
def test_replay_evaluate_refuses_a_device_it_lacks(tmp_path: Path, sound_checkpoint: Path,
                                                   capsys, device: str, message: str) -> None:
    (tmp_path / "bag").mkdir()
    code = main(["replay", str(tmp_path / "bag"), "--evaluate", str(sound_checkpoint),
                 "--device", device])
    assert code == 2 and message in capsys.readouterr().err
