"""The Audio-VLA policy model: vision + contact audio + proprio + language -> K x D actions.

Submodules import torch; the names below load lazily so ``import audio_vla_core.model.config``
(used by the CLI's argument parser) stays cheap.
"""
from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "AudioVlaModel": "modeling",
    "ModelConfig": "config",
    "preset": "config",
    "NormStats": "normalization",
    "Observation": "observation",
    "Policy": "policy",
    "save_checkpoint": "checkpoint",
    "load_checkpoint": "checkpoint",
    "load_audioclip_head": "audio",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
