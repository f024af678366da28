"""LoRA adapters (peft) per component: base weights frozen, only the adapters train.

Adapters are injected in place, so parameter names stay those of the component plus peft's
``base_layer`` / ``lora_A.default`` / ``lora_B.default`` parts.
"""
from __future__ import annotations

import warnings

from peft import LoraConfig, inject_adapter_in_model
from torch import nn

from audio_vla_core.errors import ConfigError
from audio_vla_core.model.config import LoraSpec

LORA_MARKER = "lora_"


def freeze(module: nn.Module) -> None:
    module.requires_grad_(False)


def apply_lora(module: nn.Module, spec: LoraSpec, component: str) -> None:
    """Freeze ``module`` and inject trainable LoRA adapters as ``spec`` says."""
    freeze(module)
    target = spec.target_modules
    config = LoraConfig(
        r=spec.r, lora_alpha=spec.alpha, lora_dropout=spec.dropout,
        target_modules=target if isinstance(target, str) else list(target),
    )
    with warnings.catch_warnings():
        # Adapters are never merged, so peft's note on grouped convolutions does not apply.
        warnings.filterwarnings("ignore", message=".*groups > 1.*")
        try:
            inject_adapter_in_model(config, module)
        except (ValueError, NotImplementedError) as e:
            raise ConfigError(f"LoRA on {component}: {e}") from e
    for name, param in module.named_parameters():
        param.requires_grad_(LORA_MARKER in name)


def is_lora_parameter(name: str) -> bool:
    return LORA_MARKER in name
