"""Observation assembly at a tick: which sample of each stream is used, and when to refuse."""

from __future__ import annotations

import numpy as np

from audio_vla_core.policy.assembly import AgeLimits, Assembled, ObservationAssembler, Refused

MS = 1_000_000
T0 = 10_000 * MS
BLOCK = 1764


def filled(audio_until_ms=200, skip_chunk=None, joints_until_ms=200) -> ObservationAssembler:
    a = ObservationAssembler(("third_person", "wrist"), 44100, 2, BLOCK, AgeLimits(0.1, 0.1, 0.05))
    for k in range(7):  # 30 fps frames at 0, 33, 66, ... ms; pixel value = frame index
        for cam in ("third_person", "wrist"):
            a.add_image(cam, T0 + k * 33 * MS, np.full((4, 4, 3), k, np.uint8))
    for k in range(audio_until_ms // 40):
        if k != skip_chunk:
            frames = np.arange(k * BLOCK, (k + 1) * BLOCK, dtype=np.float32)
            a.add_audio(k * BLOCK, T0 + k * 40 * MS, np.stack([frames, -frames], axis=1))
    for k in range(joints_until_ms // 5 + 1):
        a.add_joints(T0 + k * 5 * MS, np.full(7, k, np.float32))
    return a


def test_latest_at_or_before_the_tick():
    obs = filled().assemble(T0 + 170 * MS)
    assert isinstance(obs, Assembled)
    assert obs.images["wrist"][0, 0, 0] == 5  # frame at 165 ms, not the one at 198 ms
    assert obs.proprio[0] == 34  # joint state at 170 ms
    # Audio received up to 200 ms (5 chunks); the window ending at 170 ms is chunk-aligned data.
    end = round(170 * 44.1)
    np.testing.assert_array_equal(obs.audio[0], np.arange(end - BLOCK, end, dtype=np.float32))
    assert obs.audio.shape == (2, BLOCK) and obs.audio.dtype == np.float32
    assert abs(obs.ages_s["wrist"] - 0.005) < 1e-9


def test_newest_complete_audio_when_the_tick_is_ahead_of_it():
    obs = filled(audio_until_ms=160).assemble(T0 + 190 * MS)  # audio received up to 160 ms
    assert isinstance(obs, Assembled)
    assert obs.audio[0, -1] == 4 * BLOCK - 1
    assert abs(obs.ages_s["audio"] - 0.030) < 1e-4


def test_stale_inputs_are_refused_with_reasons():
    result = filled(audio_until_ms=40, joints_until_ms=100).assemble(T0 + 300 * MS)
    assert isinstance(result, Refused)
    text = "; ".join(result.reasons)
    assert "third_person image is 102 ms old (limit 100 ms)" in text
    assert "audio ends 260 ms before the tick (limit 100 ms)" in text
    assert "joint state is 200 ms old (limit 50 ms)" in text


def test_audio_gap_is_refused():
    result = filled(skip_chunk=3).assemble(T0 + 150 * MS)
    assert isinstance(result, Refused)
    assert any("audio window has a gap of" in r for r in result.reasons)


def test_nothing_yet():
    a = ObservationAssembler(("third_person",), 44100, 2, BLOCK)
    result = a.assemble(T0)
    assert isinstance(result, Refused)
    assert result.reasons == ["no third_person image yet", "no audio yet", "no joint state yet"]
