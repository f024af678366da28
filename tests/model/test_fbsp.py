"""AudioCLIP's front end: rescaling, framing, window and the FBSP projection, against hand values
and an independent numpy evaluation of the formulas."""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from audioclip_reference import blackman_harris as reference_window
from audioclip_reference import projection

from audio_vla_core.model.config import AudioHeadConfig
from audio_vla_core.model.fbsp import (
    FBSP,
    audioclip_rescale,
    blackman_harris,
    frame_count,
    frame_signal,
)


def test_rescale_maps_the_int16_range_onto_minus_one_to_one() -> None:
    x = torch.tensor([-32768.0, 32767.0, 0.0, -0.5])
    assert audioclip_rescale(x).tolist() == pytest.approx([-1.0, 1.0, 1 / 65535, 0.0], abs=1e-9)


def test_window_is_periodic_blackman_harris() -> None:
    n = 1024
    w = blackman_harris(n).double().numpy()
    np.testing.assert_allclose(w, reference_window(n), atol=1e-7)
    assert w[0] == pytest.approx(0.00006, abs=1e-9)  # a0 - a1 + a2 - a3
    assert w[n // 2] == pytest.approx(1.0, abs=1e-7)  # a0 + a1 + a2 + a3
    # Periodic (DFT-even): symmetric about n/2, so w[n - 1] equals w[1], not w[0].
    np.testing.assert_allclose(w[1:], w[1:][::-1], atol=1e-7)
    assert w[n - 1] == pytest.approx(w[1], abs=1e-9) and w[n - 1] > w[0]


@pytest.mark.parametrize(("samples", "win", "hop", "frames"), [
    (1764, 1024, 256, 4),   # one 25 Hz step at 44.1 kHz with Audio-VLA's window and hop
    (1024, 1024, 256, 1),
    (500, 1024, 256, 1),
    (1025, 1024, 256, 2),
    (1280, 1024, 256, 2),
    (1281, 1024, 256, 3),
    (44100, 1654, 561, 77),  # AudioCLIP's own framing of one second: 1 + ceil(42446 / 561)
])
def test_frame_count(samples: int, win: int, hop: int, frames: int) -> None:
    assert frame_count(samples, win, hop) == frames
    assert frame_signal(torch.zeros(2, samples), win, hop).shape == (2, frames, win)


@pytest.mark.parametrize(("samples", "left", "right"), [(1764, 14, 14), (1765, 13, 14),
                                                        (1000, 12, 12)])
def test_framing_pads_symmetrically_with_zeros(samples: int, left: int, right: int) -> None:
    signal = torch.arange(1, samples + 1, dtype=torch.float64)
    frames = frame_signal(signal, 1024, 256)
    padded = torch.cat([torch.zeros(left, dtype=torch.float64), signal,
                        torch.zeros(right, dtype=torch.float64)])
    for i, frame in enumerate(frames):
        assert torch.equal(frame, padded[i * 256: i * 256 + 1024])
    assert frames[-1, -1] == (0 if right else samples)
    assert frames[0, left] == 1.0


def test_fbsp_keeps_1025_bins_for_n_fft_2048() -> None:
    config = AudioHeadConfig(hop_length=256, win_length=1024)
    fbsp = FBSP(config.bins, config.normalized)
    assert fbsp(torch.zeros(3, 4, 2048)).shape == (3, 4, 1025, 2)


def _one_bin(m: float, fb: float, fc: float, normalized: bool = False) -> FBSP:
    fbsp = FBSP(1, normalized)
    with torch.no_grad():
        fbsp.m.fill_(m)
        fbsp.fb.fill_(fb)
        fbsp.fc.fill_(fc)
    return fbsp


def test_fbsp_hand_case_real_sinc() -> None:
    # n = 4: t = pi * [-1, -1/3, 1/3, 1]; m = fb = 1, fc = 0 -> W = sinc(t); the ends are ~0.
    z = _one_bin(m=1.0, fb=1.0, fc=0.0)(torch.ones(4, dtype=torch.float64))
    expected = 2 * math.sin(math.pi / 3) / (math.pi / 3)  # 1.6539867
    assert z[0].tolist() == pytest.approx([expected, 0.0], abs=1e-7)
    normalized = _one_bin(1.0, 1.0, 0.0, normalized=True)(torch.ones(4, dtype=torch.float64))
    assert normalized[0, 0].item() == pytest.approx(expected / 2, abs=1e-7)  # / sqrt(4)


def test_fbsp_hand_case_complex_power_of_a_negative_sinc() -> None:
    # At t = pi with fb / m = 1.5 the sinc is sin(1.5 pi) / (1.5 pi) = -0.2122066; its power
    # 0.5 is the complex root i * 0.4606589, times sqrt(fb) = sqrt(0.75): purely imaginary.
    delta_at_pi = torch.tensor([0.0, 0.0, 0.0, 1.0], dtype=torch.float64)
    z = _one_bin(m=0.5, fb=0.75, fc=0.0)(delta_at_pi)
    assert z[0].tolist() == pytest.approx([0.0, math.sqrt(0.75) * math.sqrt(1 / (1.5 * math.pi))],
                                          abs=1e-6)


@pytest.mark.parametrize("normalized", [True, False])
def test_fbsp_matches_the_formula(normalized: bool) -> None:
    rng = np.random.default_rng(0)
    bins, n = 65, 128
    m = rng.uniform(0.2, 3.0, bins)
    fb = rng.uniform(0.3, 4.0, bins)
    fc = np.arange(bins) + rng.normal(0, 0.3, bins)
    fbsp = FBSP(bins, normalized)
    with torch.no_grad():
        for name, value in (("m", m), ("fb", fb), ("fc", fc)):
            getattr(fbsp, name).copy_(torch.from_numpy(value))
    x = rng.normal(size=(3, n))
    # The parameters are float32; the reference uses exactly those values.
    m32, fb32, fc32 = (getattr(fbsp, k).detach().double().numpy() for k in ("m", "fb", "fc"))
    expected = x @ projection(m32, fb32, fc32, n, normalized).T
    got = fbsp(torch.from_numpy(x)).detach().numpy()
    assert (m32 > 0).all() and (projection(m32, fb32, fc32, n, False).imag != 0).any()
    np.testing.assert_allclose(got[..., 0], expected.real, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(got[..., 1], expected.imag, rtol=1e-9, atol=1e-9)


def test_fbsp_cache_follows_parameter_updates() -> None:
    fbsp = FBSP(8, True).requires_grad_(False)  # no gradient can flow: the cached path
    x = torch.randn(2, 32)
    before = fbsp(x)
    new = {"m": torch.full((8,), 1.5), "fb": torch.full((8,), 2.0), "fc": torch.arange(8.0)}
    fbsp.load_state_dict(new)
    loaded = fbsp(x)
    with torch.no_grad():
        fbsp.m.add_(0.25)
    nudged = fbsp(x)
    reference = FBSP(8, True)  # trainable parameters: materialised on every call
    reference.load_state_dict(new)
    assert not torch.allclose(before, loaded)
    assert torch.allclose(loaded, reference(x).detach())
    with torch.no_grad():
        reference.m.add_(0.25)
    assert torch.allclose(nudged, reference(x).detach())
    assert not torch.allclose(nudged, loaded)
