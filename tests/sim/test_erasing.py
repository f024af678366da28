"""Marks on the board texture and erasing them under the eraser pad (pure)."""

from __future__ import annotations

import numpy as np
import pytest

from audio_vla_sim.erasing import EraseConfig, MarkBoard


def board(**config) -> MarkBoard:
    b = MarkBoard((320, 240), center=(0.3, 0.1), size=(0.3, 0.4), config=EraseConfig(**config))
    b.draw_stroke([(0.25, 0.0), (0.25, 0.2)], 0.01, "red")
    return b


def pad(x: float, y: float, half: float = 0.02) -> np.ndarray:
    return np.array([(x - half, y - half), (x - half, y + half), (x + half, y + half),
                     (x + half, y - half)])


def test_stroke_area_matches_its_size():
    b = board()
    assert b.mark_area_m2() == pytest.approx(0.01 * 0.2, rel=0.1)
    assert b.texture_rgb()[b.ink > 0.9][0].tolist() == [217, 64, 60]


def test_texel_mapping_round_trips_and_follows_mujocos_orientation():
    b = board()
    corners = np.array([(0.15, 0.3), (0.45, -0.1)])  # far +y corner, near -y corner
    assert np.allclose(b.to_texel(corners), [[0.0, 0.0], [240.0, 320.0]])
    assert np.allclose(b.to_world(b.to_texel(corners)), corners)


def test_pad_below_the_force_threshold_wipes_nothing():
    b = board(min_force_n=2.0)
    before = b.mark_area_m2()
    assert b.erase(pad(0.25, 0.1), 1.9, 1.0) == 0.0
    assert b.mark_area_m2() == before


def test_pressing_long_enough_clears_only_under_the_pad():
    b = board(min_force_n=1.0, erase_time_s=0.1)
    before = b.mark_area_m2()
    removed = sum(b.erase(pad(0.25, 0.1), 5.0, 0.02) for _ in range(5))
    assert removed == pytest.approx(0.01 * 0.04, rel=0.15)
    assert b.mark_area_m2() == pytest.approx(before - removed)
    assert b.erase(pad(0.4, 0.1), 5.0, 0.1) == 0.0  # no ink there


def test_one_short_touch_only_fades_the_ink():
    b = board(erase_time_s=0.1)
    before = b.mark_area_m2()
    b.erase(pad(0.25, 0.1), 5.0, 0.02)
    assert b.mark_area_m2() == before  # 20 % lighter, still a mark
    assert b.ink.max() == pytest.approx(1.0)
    assert 0.75 < np.median(b.ink[b.ink > 0.5]) <= 1.0
