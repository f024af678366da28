"""Run checkpoints: ``<out>/step-NNNNNN/``, a policy checkpoint plus the trainer's state.

The directory is a complete :mod:`audio_vla_core.model.checkpoint` checkpoint (so
``Policy.from_checkpoint`` loads it as is), with ``trainer.safetensors`` (the AdamW moments,
named by parameter) and ``trainer.json`` (step, optimiser hyperparameters) beside it. The
trainer files are written last: a directory without ``trainer.json`` is an interrupted save
and is never resumed from.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from safetensors.torch import save_file
from transformers import PreTrainedTokenizerBase

from audio_vla_core.errors import ConfigError
from audio_vla_core.model.checkpoint import save_checkpoint
from audio_vla_core.model.errors import CheckpointError, cause
from audio_vla_core.model.modeling import AudioVlaModel
from audio_vla_core.model.tensorfile import read_tensors

TRAINER_TENSORS = "trainer.safetensors"
TRAINER_STATE = "trainer.json"
PREFIX = "step-"


def step_dir(out: Path, step: int) -> Path:
    return out / f"{PREFIX}{step:06d}"


def completed(out: Path) -> list[Path]:
    """Checkpoints of a run whose save finished, oldest first."""
    if not out.is_dir():
        return []
    return sorted(p for p in out.glob(f"{PREFIX}*") if (p / TRAINER_STATE).is_file())


@dataclass(frozen=True)
class TrainerState:
    step: int
    optimizer: dict[str, Any]  # torch optimizer state_dict


def save(out: Path, step: int, model: AudioVlaModel, tokenizer: PreTrainedTokenizerBase,
         optimizer: torch.optim.Optimizer, names: list[str]) -> Path:
    """Write the checkpoint of update ``step``; ``names`` are the optimised parameters' names
    in the optimiser's order."""
    path = save_checkpoint(model, step_dir(out, step), tokenizer=tokenizer, overwrite=True)
    state = optimizer.state_dict()
    tensors = {f"{names[i]}/{key}": value.detach().cpu().contiguous()
               for i, slots in state["state"].items() for key, value in slots.items()}
    save_file(tensors, path / TRAINER_TENSORS)
    groups = [{k: v for k, v in group.items() if k != "params"} for group in state["param_groups"]]
    meta = {"step": step, "param_groups": groups, "parameters": names}
    (path / TRAINER_STATE).write_text(json.dumps(meta, indent=2) + "\n")
    return path


def _trainer_state(path: Path) -> dict[str, Any]:
    """``trainer.json``, with the types :func:`load` relies on checked."""
    try:
        meta = json.loads(path.read_bytes().decode("utf-8"))
    except (OSError, ValueError, RecursionError) as e:
        raise CheckpointError(f"cannot read {path} ({cause(e)})") from e
    shape = {"step": int, "param_groups": list, "parameters": list}
    if not isinstance(meta, dict) or not all(isinstance(meta.get(k), t) for k, t in shape.items()):
        raise CheckpointError(f"{path} is damaged: expected an object with an integer step and "
                              "lists param_groups and parameters")
    if not all(isinstance(g, dict) for g in meta["param_groups"]):
        raise CheckpointError(f"{path} is damaged: param_groups must be objects")
    return meta


def load(path: Path, names: list[str]) -> TrainerState:
    """The trainer state saved in ``path``, for an optimiser over parameters ``names``."""
    meta = _trainer_state(path / TRAINER_STATE)
    if meta["parameters"] != names:
        raise ConfigError(f"{path} was trained with other parameters than this config trains "
                          f"({len(meta['parameters'])} vs {len(names)}); resume with its config")
    tensors = read_tensors(path / TRAINER_TENSORS)
    position = {name: i for i, name in enumerate(names)}
    slots: dict[int, dict[str, torch.Tensor]] = {}
    for key, value in tensors.items():
        name, _, slot = key.rpartition("/")
        if name not in position:
            raise CheckpointError(f"{path / TRAINER_TENSORS}: {key} is no trained parameter's")
        slots.setdefault(position[name], {})[slot] = value
    groups = [{**g, "params": list(range(len(names)))} for g in meta["param_groups"]]
    return TrainerState(meta["step"], {"state": slots, "param_groups": groups})
