"""Block stamping and the device-to-system clock mapping, with synthetic callback timings."""

from __future__ import annotations

import numpy as np
import pytest

from contact_mic.blocks import BlockStamper
from contact_mic.clock import DeviceClockMapper

SR = 44100
BLOCK = 1764
BLOCK_S = BLOCK / SR


def test_mapper_takes_the_least_delayed_observation():
    mapper = DeviceClockMapper(window=10)
    offset = 1_000_000_000
    for k, delay_ns in enumerate([3_000_000, 500_000, 2_000_000, 4_000_000]):
        mapper.update(k * 0.04, offset + round(k * 0.04 * 1e9) + delay_ns)
    assert mapper.offset_ns == offset + 500_000
    assert mapper.to_system_ns(1.0) == offset + 1_000_000_000 + 500_000


def test_mapper_follows_drift_within_its_window():
    mapper = DeviceClockMapper(window=25)
    drift = 50e-6  # 50 ppm fast crystal
    for k in range(2000):
        device = k * 0.04
        mapper.update(device, round(device * (1 + drift) * 1e9))
    expected = round(1999 * 0.04 * drift * 1e9)
    assert abs(mapper.offset_ns - expected) < 0.04 * 25 * drift * 1e9 + 1


def run_stamper(jitter_ms, overflow_at=None, lost_blocks=0):
    """Feed callbacks whose scheduling is late by ``jitter_ms``; return the timings."""
    stamper = BlockStamper(SR)
    t0_ns = 1_700_000_000_000_000_000
    timings = []
    frame = 0
    for k, late in enumerate(jitter_ms):
        if k == overflow_at:
            frame += lost_blocks * BLOCK
        adc = frame / SR
        now_device = adc + BLOCK_S + late / 1e3
        timings.append(
            stamper.block(
                BLOCK, adc, now_device, t0_ns + round(now_device * 1e9), overflow=k == overflow_at
            )
        )
        frame += BLOCK
    return timings, t0_ns


def test_stamps_are_exactly_one_block_apart_despite_callback_jitter():
    rng = np.random.default_rng(1)
    timings, t0 = run_stamper(rng.uniform(0, 15, size=200))
    stamps = np.array([t.stamp_ns for t in timings])
    assert np.all(np.diff([t.first_frame for t in timings]) == BLOCK)
    np.testing.assert_allclose(np.diff(stamps), BLOCK_S * 1e9, atol=1)
    assert stamps[0] == pytest.approx(t0, abs=1)  # the first frame's capture time


def test_overflow_shows_as_a_jump_of_the_lost_frames():
    timings, t0 = run_stamper([0.0] * 20, overflow_at=10, lost_blocks=3)
    jumps = np.diff([t.first_frame for t in timings])
    assert list(np.flatnonzero(jumps != BLOCK)) == [9]
    assert jumps[9] == 4 * BLOCK
    assert timings[10].lost_frames == 3 * BLOCK
    assert timings[10].stamp_ns == pytest.approx(t0 + 13 * BLOCK_S * 1e9, abs=1)


def test_late_callbacks_without_overflow_flag_lose_nothing():
    timings, _ = run_stamper([0, 0, 18.5, 0, 0])  # one callback 18.5 ms late
    assert [t.lost_frames for t in timings] == [0] * 5
