"""Checkpoints: a directory with ``config.json``, ``model.safetensors`` and ``tokenizer/``.

``model.safetensors`` holds what :meth:`AudioVlaModel.checkpoint_keys` names: LoRA adapters,
the non-LoRA trainables (projectors, action embeddings, action head), every buffer (BatchNorm
running statistics, normalisation bounds) and the weights of components built from config.
Frozen base weights that load from local pretrained paths stay out; ``config.json`` names
those paths. Pickles are never unpickled.
"""
from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

from safetensors import SafetensorError
from safetensors.torch import save_file
from transformers import PreTrainedTokenizerBase

from audio_vla_core.errors import ConfigError
from audio_vla_core.model.config import ModelConfig
from audio_vla_core.model.errors import CheckpointError, cause
from audio_vla_core.model.fields import shown, unknown_keys
from audio_vla_core.model.modeling import AudioVlaModel
from audio_vla_core.model.tensorfile import file_kind, match_state, read_tensors, refuse_pickle
from audio_vla_core.model.tokenizer import load_tokenizer

FORMAT = "audio-vla-checkpoint"
VERSION = 1
CONFIG_FILE = "config.json"
WEIGHTS_FILE = "model.safetensors"
TOKENIZER_DIR = "tokenizer"
PICKLE_SUFFIXES = (".pt", ".pth", ".bin", ".ckpt", ".pkl")


def save_checkpoint(model: AudioVlaModel, path: str | Path, *,
                    tokenizer: PreTrainedTokenizerBase | None = None,
                    overwrite: bool = False) -> Path:
    """Write a checkpoint directory; an existing non-empty one is replaced only if ``overwrite``."""
    path = Path(path)
    if path.exists() and any(path.iterdir()) and not overwrite:
        raise CheckpointError(f"{path} exists and is not empty (pass overwrite=True)")
    staging = path.with_name(path.name + ".partial")
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    state = model.state_dict()
    tensors = {k: state[k].detach().cpu().contiguous() for k in model.checkpoint_keys()}
    save_file(tensors, staging / WEIGHTS_FILE, metadata={"format": FORMAT,
                                                         "preset": model.config.name})
    meta = {"format": FORMAT, "version": VERSION, "model": model.config.to_dict()}
    (staging / CONFIG_FILE).write_text(json.dumps(meta, indent=2) + "\n")
    if tokenizer is not None:
        tokenizer.save_pretrained(str(staging / TOKENIZER_DIR))
    if path.exists():
        shutil.rmtree(path)
    os.replace(staging, path)
    return path


def _checkpoint_dir(path: Path) -> Path:
    try:
        if path.is_file():
            if file_kind(path) == "pickle":
                raise refuse_pickle(path)
            raise CheckpointError(f"{path} is a file; a checkpoint is a directory with "
                                  f"{CONFIG_FILE} and {WEIGHTS_FILE}")
        if not path.is_dir():
            raise CheckpointError(f"no checkpoint at {path}")
        if not (path / WEIGHTS_FILE).is_file():
            pickles = sorted(p for p in path.iterdir() if p.suffix in PICKLE_SUFFIXES)
            if pickles:
                raise refuse_pickle(pickles[0])
            raise CheckpointError(f"{path} has no {WEIGHTS_FILE}")
    except OSError as e:  # unreadable, or a name too long
        raise CheckpointError(f"cannot open checkpoint {path}: {e.strerror}") from e
    return path


def read_config(path: str | Path) -> ModelConfig:
    """The model config stored in a checkpoint directory; any fault names ``config.json``."""
    config_file = _checkpoint_dir(Path(path)) / CONFIG_FILE
    try:
        meta = json.loads(config_file.read_bytes().decode("utf-8"))
    except OSError as e:
        raise CheckpointError(f"cannot read {config_file}: {e.strerror}") from e
    except UnicodeDecodeError as e:
        raise CheckpointError(f"{config_file} is not UTF-8 text (byte {e.start})") from e
    except RecursionError as e:
        raise CheckpointError(f"{config_file} nests too deeply to be a config") from e
    except ValueError as e:  # JSONDecodeError, or an integer past Python's digit limit
        raise CheckpointError(f"{config_file} is not valid JSON ({cause(e)})") from e
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise CheckpointError(f"{config_file} is not an Audio-VLA checkpoint config (an object "
                              f"with \"format\": \"{FORMAT}\"), got {shown(meta)}")
    problem = unknown_keys(meta, ["format", "version", "model"])
    if problem:
        raise CheckpointError(f"{config_file}: {problem}")
    version = meta.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or version != VERSION:
        raise CheckpointError(f"{config_file}: format version {shown(version)}, "
                              f"this code reads version {VERSION}")
    try:
        return ModelConfig.from_dict(meta.get("model"))
    except ConfigError as e:
        raise CheckpointError(f"{config_file}: {e}") from e


def load_weights(model: AudioVlaModel, path: str | Path) -> None:
    """Load a checkpoint's tensors into ``model``; every mismatching tensor is named."""
    path = _checkpoint_dir(Path(path))
    tensors = read_tensors(path / WEIGHTS_FILE)
    saved = read_config(path).name
    state = model.state_dict()
    expected = {k: state[k].shape for k in model.checkpoint_keys()}
    match_state(expected, tensors,
                f"checkpoint {path} (preset {saved!r}) loaded into preset {model.config.name!r}")
    model.load_state_dict(tensors, strict=False)


def _build_model(config: ModelConfig, source: Path) -> AudioVlaModel:
    """The model ``config`` (read from ``source``) describes, or a CheckpointError saying why
    it cannot be built: too large to allocate, or a ``pretrained`` path that does not load."""
    try:
        return AudioVlaModel(config)
    except (OSError, RuntimeError, ValueError, MemoryError, SafetensorError) as e:
        raise CheckpointError(f"{source}: cannot build the model it describes "
                              f"({cause(e)})") from e


def load_checkpoint(path: str | Path) -> tuple[AudioVlaModel, PreTrainedTokenizerBase]:
    """The model (pretrained parts from the paths in its config) and its tokenizer."""
    path = Path(path)
    config = read_config(path)
    tokenizer_dir = path / TOKENIZER_DIR
    source = tokenizer_dir if tokenizer_dir.is_dir() else config.llm.tokenizer_path
    if source is None:
        raise CheckpointError(f"{path} has no {TOKENIZER_DIR}/ and its config names none")
    tokenizer = load_tokenizer(source)
    model = _build_model(config, path / CONFIG_FILE)
    load_weights(model, path)
    return model, tokenizer
