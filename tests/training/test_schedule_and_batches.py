"""The LR schedule and the batch order: pure functions of the step, so resuming is exact."""

from __future__ import annotations

import math

import pytest

from audio_vla_core.errors import ConfigError
from audio_vla_core.training.batches import BatchPlan
from audio_vla_core.training.schedule import learning_rate


def test_cosine_from_the_peak_to_the_floor():
    lr = [learning_rate(s, total=100, base=1e-4, minimum=1e-6) for s in range(100)]
    assert lr[0] == pytest.approx(1e-4)
    assert lr[50] == pytest.approx(1e-6 + (1e-4 - 1e-6) * 0.5)
    assert lr[99] == pytest.approx(1e-6 + (1e-4 - 1e-6) * 0.5 * (1 + math.cos(math.pi * 0.99)))
    assert all(a > b for a, b in zip(lr, lr[1:], strict=False))


def test_linear_warmup_then_cosine():
    lr = [learning_rate(s, total=20, base=1.0, warmup=4) for s in range(20)]
    assert lr[:5] == pytest.approx([0.25, 0.5, 0.75, 1.0, 1.0])
    assert lr[12] == pytest.approx(0.5)


def test_each_epoch_is_a_seeded_permutation_in_full_batches():
    plan = BatchPlan(samples=10, batch_size=4, seed=1)
    epoch = plan.epoch(0)
    assert plan.batches_per_epoch == 2 and [len(b) for b in epoch] == [4, 4]
    assert len({i for b in epoch for i in b}) == 8
    assert epoch == BatchPlan(samples=10, batch_size=4, seed=1).epoch(0)
    assert epoch != plan.epoch(1) and epoch != BatchPlan(10, 4, seed=2).epoch(0)


def test_resuming_at_a_step_draws_the_same_batches():
    plan = BatchPlan(samples=50, batch_size=8, seed=0)
    straight = [b for e in range(3) for b in plan.epoch(e)]
    epoch, first = plan.position(9)  # 6 batches per epoch: step 9 is epoch 1, batch 3
    assert (epoch, first) == (1, 3)
    assert plan.epoch(epoch, first) + plan.epoch(2) == straight[9:]


def test_ranks_split_each_global_batch():
    shares = [BatchPlan(50, 8, seed=0, world_size=2, rank=r).epoch(0) for r in (0, 1)]
    whole = BatchPlan(50, 8, seed=0).epoch(0)
    assert [a + b for a, b in zip(*shares, strict=True)] == whole


@pytest.mark.parametrize(("samples", "batch", "world", "message"),
                         [(5, 8, 1, "fewer than one batch"), (50, 8, 3, "split evenly")])
def test_impossible_plans_are_refused(samples, batch, world, message):
    with pytest.raises(ConfigError, match=message):
        BatchPlan(samples, batch, seed=0, world_size=world)
