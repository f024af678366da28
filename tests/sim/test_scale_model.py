"""The simulated scale's filtering and settling (pure)."""

from __future__ import annotations

import pytest

from audio_vla_sim.scale import G, ScaleModel, ScaleModelConfig


def feed(scale: ScaleModel, grams, t0: float = 0.0, dt: float = 0.005) -> float:
    t = t0
    for g in grams:
        scale.add(t, g / 1000 * G)
        t += dt
    return t


def test_steady_noisy_load_reads_its_mean_plus_the_bowl_and_settles():
    scale = ScaleModel(ScaleModelConfig(tare_mass_g=100.0))
    feed(scale, [45.0 + (0.3 if k % 2 else -0.3) for k in range(100)])
    value = scale.reading()
    assert value is not None and value.stable and value.grams == pytest.approx(145.0)


def test_a_changing_load_is_not_stable():
    scale = ScaleModel(ScaleModelConfig(tare_mass_g=0.0))
    feed(scale, [45.0 - 0.05 * k for k in range(100)])  # 10 g/s poured out
    value = scale.reading()
    assert value is not None and not value.stable
    assert value.grams == pytest.approx(45.0 - 0.05 * 99 + 1.5, abs=0.2)  # window mean


def test_nothing_read_yet():
    assert ScaleModel().reading() is None
