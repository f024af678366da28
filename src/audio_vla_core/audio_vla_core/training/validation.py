"""Validation L1: the training loss's metric (L1 of normalised actions, padding masked) over
the held-out episodes, summed exactly across DDP processes."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from contextlib import AbstractContextManager

import torch

from audio_vla_core.model.modeling import AudioVlaModel
from audio_vla_core.training.batching import Batch
from audio_vla_core.training.distributed import Distributed


def error_sums(model: AudioVlaModel, predicted: torch.Tensor,
               batch: Batch) -> tuple[torch.Tensor, torch.Tensor]:
    """Summed absolute error over unmasked elements, and the number of those elements."""
    target = model.normalizer.actions(batch.actions)
    weights = batch.action_mask[..., None].to(torch.float32).expand_as(target)
    return ((predicted.float() - target).abs() * weights).sum(), weights.sum()


@torch.no_grad()
def validate(model: AudioVlaModel, batches: Iterable[Batch], dist: Distributed,
             autocast: Callable[[], AbstractContextManager]) -> float | None:
    """Mean L1 over all processes' ``batches``; None when no process had any."""
    was_training = model.training
    model.eval()
    total, count = 0.0, 0.0
    for batch in batches:
        batch = batch.to(dist.device)
        with autocast():
            predicted = model(batch.inputs)
        error, weight = error_sums(model, predicted, batch)
        total, count = total + error.item(), count + weight.item()
    model.train(was_training)
    total, count = dist.sum(total, count)
    return total / count if count else None
