"""Audio windows by time: exact samples, gaps zero-filled and flagged, eviction."""

from __future__ import annotations

import numpy as np
import pytest

from audio_vla_core.audio_window import AudioRing

SR = 44100
BLOCK = 1764
STEP_NS = 40_000_000
T0 = 5_000_000_000


def chunk(k: int) -> np.ndarray:
    frames = np.arange(k * BLOCK, (k + 1) * BLOCK, dtype=np.float32)
    return np.stack([frames, -frames], axis=1)


def filled(ks, capacity_s=5.0) -> AudioRing:
    ring = AudioRing(SR, 2, capacity_s)
    for k in ks:
        ring.add(k * BLOCK, T0 + k * STEP_NS, chunk(k))
    return ring


def test_window_ending_at_a_chunk_boundary_is_that_chunk():
    window = filled(range(5)).window(T0 + 3 * STEP_NS, BLOCK)
    assert window.complete and window.end_frame == 3 * BLOCK
    np.testing.assert_array_equal(window.samples, chunk(2))


def test_window_across_chunks_and_several_steps():
    window = filled(range(5)).window(T0 + 3 * STEP_NS + STEP_NS // 2, 2 * BLOCK)
    end = 3 * BLOCK + BLOCK // 2
    np.testing.assert_array_equal(window.samples[:, 0], np.arange(end - 2 * BLOCK, end))
    assert window.complete


def test_missing_chunk_is_zero_filled_and_flagged():
    window = filled([0, 1, 3, 4]).window(T0 + 4 * STEP_NS, 3 * BLOCK)
    assert window.missing_frames == BLOCK
    assert not window.valid[BLOCK : 2 * BLOCK].any() and window.valid[:BLOCK].all()
    assert not window.samples[BLOCK : 2 * BLOCK].any()
    np.testing.assert_array_equal(window.samples[2 * BLOCK :], chunk(3))


def test_future_and_past_are_flagged():
    ring = filled(range(3))
    ahead = ring.window(T0 + 4 * STEP_NS, BLOCK)  # a step after the newest chunk ends
    assert ahead.missing_frames == BLOCK
    before = ring.window(T0 - STEP_NS, BLOCK)
    assert before.missing_frames == BLOCK and before.end_frame == 0


def test_old_chunks_are_evicted():
    ring = filled(range(200), capacity_s=1.0)
    assert len(ring) == 25  # exactly 1 s of chunks
    window = ring.window_frames(100 * BLOCK, BLOCK)
    assert window.missing_frames == BLOCK


def test_shape_is_checked():
    with pytest.raises(ValueError, match=r"expected frames x 2 samples, got shape \(1764, 1\)"):
        AudioRing(SR, 2).add(0, T0, np.zeros((BLOCK, 1), np.float32))
