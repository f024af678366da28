"""A run checkpoint's trainer state: read back as saved, and damage is one CheckpointError line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch
from safetensors.torch import save_file

from audio_vla_core.model.errors import CheckpointError
from audio_vla_core.training.checkpointing import TRAINER_STATE, TRAINER_TENSORS, load

NAMES = ["head.weight", "head.bias"]


@pytest.fixture
def saved(tmp_path: Path) -> Path:
    """Trainer files as ``checkpointing.save`` writes them, for two parameters."""
    save_file({"head.weight/exp_avg": torch.ones(2, 3), "head.bias/exp_avg": torch.zeros(2)},
              tmp_path / TRAINER_TENSORS)
    meta = {"step": 15, "param_groups": [{"lr": 0.001}], "parameters": NAMES}
    (tmp_path / TRAINER_STATE).write_text(json.dumps(meta))
    return tmp_path


def test_the_saved_state_loads(saved: Path) -> None:
    state = load(saved, NAMES)
    assert state.step == 15 and state.optimizer["param_groups"] == [{"lr": 0.001, "params": [0, 1]}]
    assert torch.equal(state.optimizer["state"][0]["exp_avg"], torch.ones(2, 3))


@pytest.mark.parametrize(("file", "content", "message"), [
    (TRAINER_STATE, b"\xff{", r"cannot read .*trainer.json \(UnicodeDecodeError: "),
    (TRAINER_STATE, b'{"step": ', r"cannot read .*trainer.json \(JSONDecodeError: "),
    (TRAINER_STATE, b"[1]", r"trainer.json is damaged: expected an object with an integer step"),
    (TRAINER_STATE, b'{"step": "15", "param_groups": [], "parameters": []}',
     r"trainer.json is damaged: expected an object with an integer step"),
    (TRAINER_STATE, b'{"step": 15, "param_groups": [3], "parameters": []}',
     r"trainer.json is damaged: param_groups must be objects"),
    (TRAINER_TENSORS, b"", r"trainer.safetensors is empty"),
])
def test_damaged_trainer_files_are_named(saved: Path, file: str, content: bytes,
                                         message: str) -> None:
    (saved / file).write_bytes(content)
    with pytest.raises(CheckpointError, match=message) as error:
        load(saved, NAMES)
    assert "\n" not in str(error.value)


def test_moments_of_an_unknown_parameter_are_named(saved: Path) -> None:
    save_file({"tail.weight/exp_avg": torch.ones(1)}, saved / TRAINER_TENSORS)
    with pytest.raises(CheckpointError, match=r"tail.weight/exp_avg is no trained parameter's"):
        load(saved, NAMES)
