"""Which samples form each batch: a seeded permutation per epoch, each global batch split
evenly over the DDP processes. The order is a pure function of (seed, step), so a resumed
run draws exactly the batches the interrupted one would have."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from audio_vla_core.errors import ConfigError


@dataclass(frozen=True)
class BatchPlan:
    samples: int
    batch_size: int  # global
    seed: int
    world_size: int = 1
    rank: int = 0

    def __post_init__(self) -> None:
        if self.batch_size % self.world_size:
            raise ConfigError(f"batch_size {self.batch_size} does not split evenly over "
                              f"{self.world_size} processes")
        if self.samples < self.batch_size:
            raise ConfigError(f"the training episodes have {self.samples} steps, fewer than "
                              f"one batch of {self.batch_size}")

    @property
    def per_rank(self) -> int:
        return self.batch_size // self.world_size

    @property
    def batches_per_epoch(self) -> int:
        """Full batches only: the permutation's remainder is left out of that epoch."""
        return self.samples // self.batch_size

    def position(self, step: int) -> tuple[int, int]:
        """``(epoch, batch within the epoch)`` of update ``step``."""
        return divmod(step, self.batches_per_epoch)

    def epoch(self, epoch: int, first_batch: int = 0) -> list[list[int]]:
        """This rank's sample indices of the epoch's batches from ``first_batch`` on."""
        order = np.random.default_rng([self.seed, epoch]).permutation(self.samples)
        batches = []
        for b in range(first_batch, self.batches_per_epoch):
            start = b * self.batch_size + self.rank * self.per_rank
            batches.append(order[start : start + self.per_rank].tolist())
        return batches
