"""Errors of the policy model; each names the file, tensor or field at fault."""
from __future__ import annotations

from audio_vla_core.errors import AudioVlaError


class ModelError(AudioVlaError):
    """Root of the model's errors."""


class CheckpointError(ModelError):
    """A checkpoint (or weights or tokenizer file) is missing, damaged, unsafe (a pickle) or
    does not fit the model it is loaded into."""


class ObservationError(ModelError, ValueError):
    """An observation passed to the policy has the wrong keys, shapes or dtypes."""


def cause(error: BaseException) -> str:
    """A library's exception as one line of a message: its type and first line."""
    text = str(error).strip().splitlines()
    return f"{type(error).__name__}: {text[0]}" if text else type(error).__name__
