"""Errors of the policy model; each names the file, tensor or field at fault."""
from __future__ import annotations

from audio_vla_core.errors import AudioVlaError


class ModelError(AudioVlaError):
    """Root of the model's errors."""


class CheckpointError(ModelError):
    """A checkpoint is missing, unsafe (a pickle) or does not fit the model it is loaded into."""


class ObservationError(ModelError, ValueError):
    """An observation passed to the policy has the wrong keys, shapes or dtypes."""
