"""Min/max normalisation of joint actions and proprio to [-1, 1], stored in the checkpoint.

OpenVLA-OFT found that absolute joint actions need the dataset's full min/max bounds: q99
clipping cuts off joint angles a task needs. Proprio is normalised the same way and clipped,
so an arm outside the training range still gives in-range inputs. A dimension that never
moved (min == max) maps to 0 and back to its constant.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from audio_vla_core.model.config import ModelConfig
from audio_vla_core.model.errors import ModelError


@dataclass(frozen=True)
class NormStats:
    """Per-dimension bounds in robot units (rad for joints, m for the gripper)."""

    action_min: np.ndarray
    action_max: np.ndarray
    proprio_min: np.ndarray
    proprio_max: np.ndarray

    @classmethod
    def from_samples(cls, actions: np.ndarray, proprio: np.ndarray) -> NormStats:
        """Bounds of ``actions [N, D]`` and ``proprio [N, P]`` from a dataset."""
        actions = np.asarray(actions, dtype=np.float32).reshape(-1, np.shape(actions)[-1])
        proprio = np.asarray(proprio, dtype=np.float32).reshape(-1, np.shape(proprio)[-1])
        return cls(actions.min(0), actions.max(0), proprio.min(0), proprio.max(0))


def _to_unit(x: torch.Tensor, low: torch.Tensor, high: torch.Tensor) -> torch.Tensor:
    span = high - low
    moved = span > 0
    unit = 2.0 * (x - low) / torch.where(moved, span, torch.ones_like(span)) - 1.0
    return torch.where(moved, unit, torch.zeros_like(unit)).clamp(-1.0, 1.0)


class Normalizer(nn.Module):
    """Holds the bounds as buffers (so they travel in the state dict); NaN until set."""

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        for name, dim in (("action", config.action_dim), ("proprio", config.proprio_dim)):
            self.register_buffer(f"{name}_min", torch.full((dim,), float("nan")))
            self.register_buffer(f"{name}_max", torch.full((dim,), float("nan")))

    def set_stats(self, stats: NormStats) -> None:
        for name in ("action_min", "action_max", "proprio_min", "proprio_max"):
            value = torch.as_tensor(np.asarray(getattr(stats, name), dtype=np.float32))
            buffer = getattr(self, name)
            if value.shape != buffer.shape:
                raise ModelError(f"{name} has shape {list(value.shape)}, "
                                 f"the model expects {list(buffer.shape)}")
            buffer.copy_(value)
        if not self.is_set():
            raise ModelError("normalisation statistics contain NaN or inf")
        if (self.action_max < self.action_min).any() or (self.proprio_max < self.proprio_min).any():
            raise ModelError("normalisation statistics have max < min")

    def is_set(self) -> bool:
        return all(bool(torch.isfinite(b).all()) for b in self.buffers())

    def require(self) -> None:
        if not self.is_set():
            raise ModelError("normalisation statistics are not set: call "
                             "model.normalizer.set_stats(NormStats.from_samples(...)) first")

    def proprio(self, x: torch.Tensor) -> torch.Tensor:
        return _to_unit(x, self.proprio_min, self.proprio_max)

    def actions(self, x: torch.Tensor) -> torch.Tensor:
        return _to_unit(x, self.action_min, self.action_max)

    def unnormalize_actions(self, a: torch.Tensor) -> torch.Tensor:
        """[-1, 1] -> robot units."""
        span = self.action_max - self.action_min
        return (a.clamp(-1.0, 1.0) + 1.0) * 0.5 * span + self.action_min
