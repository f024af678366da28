"""The training loop: data, model, optimiser, schedule, validation and checkpoints of a run.

One update per step on a global batch of ``batch_size`` samples. Under DDP each process
takes its share of every batch and the loss is weighted by the share's unmasked elements, so
the update equals the single-process one (on GPUs BatchNorm is synchronised too; on the CPU
the audio trunk's BatchNorm sees each process's share only). Progress (loss, lr, steps/s) is
a tqdm bar on the main process; every ``log_every`` steps and every validation is a line of
``<out>/metrics.jsonl``.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.nn.parallel import DistributedDataParallel
from torch.utils.data import DataLoader
from tqdm import tqdm

from audio_vla_core.data.augment import ImageAugment
from audio_vla_core.data.dataset import EpisodeDataset, init_worker
from audio_vla_core.data.discovery import find_bags
from audio_vla_core.data.index import EpisodeIndex
from audio_vla_core.data.index_cache import cached_index
from audio_vla_core.data.spec import DatasetSpec
from audio_vla_core.data.split import split_episodes
from audio_vla_core.data.stats import DatasetStats
from audio_vla_core.errors import ConfigError
from audio_vla_core.model.checkpoint import TOKENIZER_DIR, load_weights
from audio_vla_core.model.modeling import AudioVlaModel
from audio_vla_core.model.tokenizer import load_tokenizer
from audio_vla_core.training import checkpointing
from audio_vla_core.training.batches import BatchPlan
from audio_vla_core.training.batching import Batch, Collator
from audio_vla_core.training.config import CONFIG_FILE, TrainConfig, save_config
from audio_vla_core.training.distributed import Distributed, start
from audio_vla_core.training.schedule import learning_rate
from audio_vla_core.training.tokenizer import run_tokenizer
from audio_vla_core.training.validation import error_sums, validate

log = logging.getLogger(__name__)
METRICS_FILE = "metrics.jsonl"


@dataclass
class TrainResult:
    first_step: int
    step: int
    seconds: float
    checkpoint: Path | None
    train_episodes: int
    val_episodes: int
    samples: int
    loss: float | None = None
    val_l1: list[tuple[int, float]] = field(default_factory=list)
    damaged_chunks: int = 0  # left out of the episodes' scans (each logged once)

    @property
    def steps_per_s(self) -> float:
        return (self.step - self.first_step) / self.seconds if self.seconds > 0 else 0.0


def index_episodes(config: TrainConfig, spec: DatasetSpec, show: bool) -> list[EpisodeIndex]:
    """The index of every bag the data patterns match (scanned once, then cached)."""
    cache = Path(config.index_cache).expanduser() if config.index_cache else None
    bags = find_bags(config.data)
    return [cached_index(bag, spec, cache)
            for bag in tqdm(bags, desc="indexing bags", unit="bag", disable=not show,
                            leave=False)]


class Trainer:
    """One run; :meth:`run` trains to ``config.steps`` (or ``stop_at``) and saves."""

    def __init__(self, config: TrainConfig, dist: Distributed, *, resume: bool = False) -> None:
        self.config = config
        self.out = Path(config.out)
        self.dist = dist
        done = checkpointing.completed(self.out)
        if done and not resume:
            raise ConfigError(f"{self.out} already has checkpoints; pass --resume to continue "
                              f"that run or choose another --out")
        if resume and not done:
            raise ConfigError(f"{self.out} has no finished checkpoint to resume from")
        torch.manual_seed(config.seed)
        if dist.device.type == "cpu" and "OMP_NUM_THREADS" not in os.environ:
            # leave the DataLoader workers their cores: on 2 cores, tiny trains 2x faster so
            torch.set_num_threads(max(1, len(os.sched_getaffinity(0)) - config.num_workers))
        self.model_config = config.model_config()
        self.spec = DatasetSpec.for_model(self.model_config)
        episodes = index_episodes(config, self.spec, self.dist.is_main)
        self.train_episodes, self.val_episodes = split_episodes(episodes, config.val_fraction)
        if not self.train_episodes:
            raise ConfigError("no training episodes left after the validation split")
        self.model = AudioVlaModel(self.model_config)
        self.names = [n for n, p in self.model.named_parameters() if p.requires_grad]
        self.optimizer = torch.optim.AdamW(
            [p for p in self.model.parameters() if p.requires_grad],
            lr=config.lr, weight_decay=config.weight_decay)
        self.step = 0
        if resume:
            self._restore(done[-1])
        else:
            self.tokenizer = run_tokenizer(self.model_config, config.tokenizer,
                                           [e.instruction for e in episodes])
            self.model.normalizer.set_stats(DatasetStats.of(self.train_episodes).norm_stats())
        self.first_step = self.step
        self.model.to(self.dist.device)
        self.network: torch.nn.Module = self.model
        if self.dist.active:
            ids = None
            if self.dist.device.type == "cuda":
                # BatchNorm (the audio trunk) then normalises over the global batch, as one
                # process would; SyncBatchNorm is GPU-only, so CPU runs keep per-process stats.
                torch.nn.SyncBatchNorm.convert_sync_batchnorm(self.model)
                ids = [self.dist.device.index]
            self.network = DistributedDataParallel(self.model, device_ids=ids)
        self.collator = Collator(self.model_config, self.tokenizer)
        self.train_data = EpisodeDataset(self.train_episodes, self.spec, seed=config.seed,
                                         augment=ImageAugment() if config.augment else None)
        self.val_data = EpisodeDataset(self.val_episodes, self.spec)
        self.plan = BatchPlan(len(self.train_data), config.batch_size, config.seed,
                              self.dist.world_size, self.dist.rank)
        self.bf16 = self.dist.device.type == "cuda" and torch.cuda.is_bf16_supported()

    def _restore(self, path: Path) -> None:
        state = checkpointing.load(path, self.names)
        load_weights(self.model, path)
        self.tokenizer = load_tokenizer(path / TOKENIZER_DIR)
        self.optimizer.load_state_dict(state.optimizer)
        self.step = state.step
        torch.manual_seed(self.config.seed + self.step)
        log.info("resuming %s at step %d", path, self.step)

    def autocast(self) -> contextlib.AbstractContextManager:
        if self.bf16:
            return torch.autocast("cuda", dtype=torch.bfloat16)
        return contextlib.nullcontext()

    def _loader(self, dataset: EpisodeDataset, batches: list[list[int]]) -> DataLoader:
        workers = self.config.num_workers
        return DataLoader(dataset, batch_sampler=batches, collate_fn=self.collator,
                          num_workers=workers, pin_memory=self.dist.device.type == "cuda",
                          prefetch_factor=4 if workers else None, worker_init_fn=init_worker)

    def train_batches(self) -> Iterator[Batch]:
        """Batches from the current step on, epoch after epoch."""
        epoch, first = self.plan.position(self.step)
        while True:
            self.train_data.set_epoch(epoch)
            yield from self._loader(self.train_data, self.plan.epoch(epoch, first))
            epoch, first = epoch + 1, 0

    def val_batches(self) -> list[list[int]]:
        """This rank's share of the validation steps (at most ``val_samples``, evenly spread
        over the held-out episodes), in batches."""
        steps = np.arange(len(self.val_data))
        limit = self.config.val_samples
        if limit is not None and limit < len(steps):
            steps = np.unique(np.linspace(0, len(steps) - 1, limit).round().astype(int))
        mine = steps[self.dist.rank :: self.dist.world_size].tolist()
        per_rank = self.plan.per_rank
        return [mine[i : i + per_rank] for i in range(0, len(mine), per_rank)]

    def validate(self) -> float | None:
        if not len(self.val_data):
            return None
        loader = self._loader(self.val_data, self.val_batches())
        return validate(self.model, loader, self.dist, self.autocast)

    def update(self, batch: Batch, lr: float) -> float:
        """One optimiser step; returns the global batch's loss."""
        for group in self.optimizer.param_groups:
            group["lr"] = lr
        batch = batch.to(self.dist.device)
        with self.autocast():
            predicted = self.network(batch.inputs)
        error, weight = error_sums(self.model, predicted, batch)
        total_weight = self.dist.sum(weight.item())[0]
        # Each process's share of the global mean; DDP averages gradients, hence the factor.
        loss = error * (self.dist.world_size / max(total_weight, 1.0))
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if self.config.grad_clip > 0:
            torch.nn.utils.clip_grad_norm_(self.model.parameters(), self.config.grad_clip)
        self.optimizer.step()
        return self.dist.sum(loss.item())[0] / self.dist.world_size

    def run(self, stop_at: int | None = None) -> TrainResult:
        config = self.config
        last = config.steps if stop_at is None else min(stop_at, config.steps)
        if last <= self.step:
            raise ConfigError(f"the run is at step {self.step}; nothing to do up to {last}")
        if self.dist.is_main:
            self.out.mkdir(parents=True, exist_ok=True)
            save_config(config, self.out / CONFIG_FILE)
            self._trim_log()
        result = TrainResult(
            self.first_step, self.step, 0.0, None, len(self.train_episodes),
            len(self.val_episodes), len(self.train_data),
            damaged_chunks=sum(len(e.damaged_chunks)
                               for e in (*self.train_episodes, *self.val_episodes)))
        if self.step == 0 and config.val_every:
            self._record_val(result)
        self.model.train()
        bar = tqdm(total=config.steps, initial=self.step, unit="step", dynamic_ncols=True,
                   disable=not self.dist.is_main)
        started = time.perf_counter()
        batches = self.train_batches()
        while self.step < last:
            lr = learning_rate(self.step, total=config.steps, base=config.lr,
                               minimum=config.min_lr, warmup=config.warmup_steps)
            result.loss = self.update(next(batches), lr)
            self.step += 1
            rate = (self.step - self.first_step) / (time.perf_counter() - started)
            bar.update(1)
            bar.set_postfix(loss=f"{result.loss:.4f}", lr=f"{lr:.2e}", steps_per_s=f"{rate:.2f}")
            if self.step % config.log_every == 0 or self.step == last:
                self._log({"step": self.step, "loss": result.loss, "lr": lr, "steps_per_s": rate})
            if config.val_every and self.step % config.val_every == 0:
                self._record_val(result)
            if self.step == last or (config.save_every and self.step % config.save_every == 0):
                result.checkpoint = self._save()
        bar.close()
        result.step, result.seconds = self.step, time.perf_counter() - started
        self.train_data.close()
        self.val_data.close()
        return result

    def _record_val(self, result: TrainResult) -> None:
        l1 = self.validate()
        if l1 is not None:
            result.val_l1.append((self.step, l1))
            self._log({"step": self.step, "val_l1": l1})
            if self.dist.is_main:
                tqdm.write(f"step {self.step}: validation L1 {l1:.4f}")

    def _trim_log(self) -> None:
        """Keep the log up to the step the run (re)starts from: lines after the checkpoint
        of a resumed run, or of an earlier run that never saved, would be repeated."""
        path = self.out / METRICS_FILE
        if not path.is_file():
            return
        if self.step == 0:
            path.unlink()
            return
        lines = path.read_text().splitlines(keepends=True)
        path.write_text("".join(x for x in lines if json.loads(x)["step"] <= self.step))

    def _log(self, record: dict[str, Any]) -> None:
        if self.dist.is_main:
            with (self.out / METRICS_FILE).open("a") as f:
                f.write(json.dumps(record) + "\n")

    def _save(self) -> Path:
        path = checkpointing.step_dir(self.out, self.step)
        if self.dist.is_main:
            checkpointing.save(self.out, self.step, self.model, self.tokenizer,
                               self.optimizer, self.names)
        self.dist.barrier()
        return path


def train(config: TrainConfig, *, resume: bool = False, stop_at: int | None = None) -> TrainResult:
    """Train (or continue) the run ``config`` describes; see :class:`Trainer`."""
    dist = start(config.device)
    try:
        return Trainer(config, dist, resume=resume).run(stop_at)
    finally:
        dist.close()
