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


def feed(stamper, t0_ns, frame, late_ms=0.0, *, overflow=False, adc_error_frames=0, jack=True):
    """One callback for the block starting at device frame ``frame``. ``jack``: like JACK,
    PortAudio's ``currentTime - inputBufferAdcTime`` is one block whatever the callback's delay,
    so the delay shows in the observation; otherwise (ALSA) the stream times absorb it."""
    adc = (frame + adc_error_frames) / SR
    now_device = adc + BLOCK_S + (0.0 if jack else late_ms / 1e3)
    system_ns = t0_ns + round((frame / SR + BLOCK_S + late_ms / 1e3) * 1e9)
    return stamper.block(BLOCK, adc, now_device, system_ns, overflow, monotonic_ns=system_ns)


def run_device(blocks, *, lose_at=None, lost=0, flag=False, adc_error_frames=0, late_ms=None):
    stamper = BlockStamper(SR)
    t0 = 1_700_000_000_000_000_000
    frame, timings = 0, []
    for k in range(blocks):
        if k == lose_at:
            frame += lost
        timings.append(
            feed(
                stamper,
                t0,
                frame,
                (late_ms or {}).get(k, 0.0),
                overflow=flag and k == lose_at,
                adc_error_frames=adc_error_frames if flag and k == lose_at else 0,
            )
        )
        frame += BLOCK
    return timings, t0


def test_a_loss_portaudio_does_not_flag_is_found_by_the_device_clock():
    timings, t0 = run_device(120, lose_at=100, lost=441)  # one JACK period, no overflow flag
    lost = {k: t.lost_frames for k, t in enumerate(timings) if t.lost_frames}
    assert lost == {107: 441}  # charged once CONFIRM_BLOCKS blocks in a row were all late
    assert timings[-1].first_frame == 119 * BLOCK + 441
    # From there on the stamps are the capture times again.
    expected = t0 + round((119 * BLOCK + 441) / SR * 1e9)
    assert timings[-1].stamp_ns == pytest.approx(expected, abs=20_000)


def test_a_flagged_overflow_is_sized_by_the_clock_when_the_adc_time_claims_more():
    # The JACK server ran late and flagged an xrun; its time estimate jumped 100 frames, but the
    # block came on time: nothing was lost.
    timings, _ = run_device(100, lose_at=90, lost=0, flag=True, adc_error_frames=100)
    assert [t.lost_frames for t in timings] == [0] * 100
    assert np.all(np.diff([t.first_frame for t in timings]) == BLOCK)


def test_a_flagged_overflow_the_clock_confirms_keeps_the_adc_size():
    timings, _ = run_device(100, lose_at=90, lost=882, flag=True, adc_error_frames=-8)
    assert [k for k, t in enumerate(timings) if t.lost_frames] == [90]
    assert timings[90].lost_frames == 874  # PortAudio's own ADC times, within the tolerance


def test_the_first_seconds_do_not_set_the_reference():
    # The stream's first blocks came early (a JACK graph settling); later ones are all later.
    late = {k: 0.0 for k in range(30)} | {k: 30.0 for k in range(30, 200)}
    timings, _ = run_device(200, late_ms=late)
    assert [t.lost_frames for t in timings] == [0] * 200


def test_jack_callbacks_late_now_and_then_are_not_losses():
    rng = np.random.default_rng(5)
    late = {int(k): float(rng.uniform(2.5, 18.0)) for k in rng.choice(400, 120, replace=False)}
    for k in range(200, 207):  # seven late in a row, fewer than CONFIRM_BLOCKS
        late[k] = 6.0
    timings, _ = run_device(400, late_ms=late)
    assert [t.lost_frames for t in timings] == [0] * 400


def test_a_stepped_system_clock_is_not_a_loss():
    stamper = BlockStamper(SR)
    t0 = 1_700_000_000_000_000_000
    lost = []
    for k in range(150):
        frame = k * BLOCK
        adc = frame / SR
        steady = t0 + round((adc + BLOCK_S) * 1e9)
        wall = steady + (1_000_000_000 if k >= 100 else 0)  # the system clock steps 1 s ahead
        t = stamper.block(BLOCK, adc, adc + BLOCK_S, wall, False, monotonic_ns=steady)
        lost.append(t.lost_frames)
    assert lost == [0] * 150
