"""AudioCLIP's audio front end: int16-range rescaling, its own framing, and the FBSP projection.

AudioCLIP does not use ``torch.stft``: it frames the wave itself (symmetric zero padding to
whole frames), windows each frame with a periodic Blackman-Harris window, zero-pads it to
``n_fft`` and projects it onto learned complex frequency kernels (the FBSP layer: a windowed
sinc raised to a complex power, times a complex exponential, per output bin). Every step here
matches its arithmetic so that AudioCLIP's trained weights give AudioCLIP's features.
"""
from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

INT16_SCALE = 32768.0
# Periodic 4-term Blackman-Harris coefficients (what scipy's get_window('blackmanharris') uses).
BLACKMAN_HARRIS = (0.35875, 0.48829, 0.14128, 0.01168)
FBSP_EPS = 1e-8


def audioclip_rescale(samples: torch.Tensor) -> torch.Tensor:
    """AudioCLIP's input scaling of int16-range floats: ``((x + 32768) * 2) / 65535 - 1``.

    Note it is not ``x / 32768``: it maps [-32768, 32767] onto [-1, 1] exactly, which leaves a
    DC offset of 1/65535 on silence that the trained weights have always seen.
    """
    return ((samples + 32768.0) * 2.0) / 65535.0 - 1.0


def blackman_harris(length: int, dtype: torch.dtype = torch.float32) -> torch.Tensor:
    """Periodic Blackman-Harris window of ``length`` samples (computed in float64, then cast)."""
    n = torch.arange(length, dtype=torch.float64)
    phase = 2.0 * math.pi * n / length
    a0, a1, a2, a3 = BLACKMAN_HARRIS
    window = a0 - a1 * torch.cos(phase) + a2 * torch.cos(2 * phase) - a3 * torch.cos(3 * phase)
    return window.to(dtype)


def frame_count(samples: int, win_length: int, hop_length: int) -> int:
    """AudioCLIP's frame count: 1 + ceil((N - win) / hop), or 1 when N <= win."""
    if samples <= win_length:
        return 1
    return 1 + -(-(samples - win_length) // hop_length)


def frame_signal(signal: torch.Tensor, win_length: int, hop_length: int) -> torch.Tensor:
    """``[..., N]`` -> ``[..., frames, win_length]``, zero-padded symmetrically to whole frames.

    The padding is split floor/ceil (left/right), as in AudioCLIP.
    """
    samples = signal.shape[-1]
    frames = frame_count(samples, win_length, hop_length)
    pad = (frames - 1) * hop_length + win_length - samples
    padded = F.pad(signal, (pad // 2, pad - pad // 2))
    return padded.unfold(-1, win_length, hop_length)


def _sinc(x: torch.Tensor) -> torch.Tensor:
    """Unnormalised sinc, sin(x)/x with sinc(0) = 1."""
    return torch.where(x == 0, torch.ones_like(x), torch.sin(x) / x)


class FBSP(nn.Module):
    """AudioCLIP's learned frequency projection, without bias: ``[..., n] -> [..., bins, 2]``.

    For output bin k and input position j, with ``t_j = pi * linspace(-1, 1, n)_j + 1e-8``::

        W[k, j] = sqrt(fb_k) * sinc(fb_k * t_j / (m_k + 1e-8)) ** m_k * exp(-i * fc_k * t_j)

    where the power of the real sinc is the complex one (a negative base gets phase ``m * pi``),
    divided by ``sqrt(n)`` when ``normalized``. The output is ``x @ W^T`` as (real, imag).
    ``m = 0``, ``fb = 1``, ``fc = k`` is AudioCLIP's initialisation.

    The projection is cached while no gradient can flow into ``m``, ``fb``, ``fc`` (inference,
    or training with the front end frozen): materialising it costs far more than applying it.
    It is kept as one contiguous ``[2 * bins, n]`` matrix (real rows, then imaginary rows), so
    a single matmul applies it.
    """

    def __init__(self, bins: int, normalized: bool) -> None:
        super().__init__()
        self.bins = bins
        self.normalized = normalized
        self.m = nn.Parameter(torch.zeros(bins))
        self.fb = nn.Parameter(torch.ones(bins))
        self.fc = nn.Parameter(torch.arange(bins, dtype=torch.float32))
        self._cache: tuple[tuple, torch.Tensor] | None = None

    def projection(self, n: int, dtype: torch.dtype, device: torch.device) -> torch.Tensor:
        """``[2 * bins, n]``: the real parts of W for inputs of length ``n``, then the imaginary."""
        params = (self.m, self.fb, self.fc)
        if torch.is_grad_enabled() and any(p.requires_grad for p in params):
            return self._materialize(n, dtype, device)
        key = (n, dtype, device, *((p.data_ptr(), p._version) for p in params))
        if self._cache is None or self._cache[0] != key:
            self._cache = (key, self._materialize(n, dtype, device).detach())
        return self._cache[1]

    def _materialize(self, n: int, dtype: torch.dtype, device: torch.device) -> torch.Tensor:
        t = math.pi * torch.linspace(-1.0, 1.0, n, dtype=dtype, device=device) + FBSP_EPS
        m, fb, fc = (p.to(dtype).reshape(-1, 1) for p in (self.m, self.fb, self.fc))
        envelope = _sinc(fb * t / (m + FBSP_EPS))
        magnitude = envelope.abs() ** m
        phase = m * math.pi * (envelope < 0).to(dtype)
        window_re, window_im = magnitude * torch.cos(phase), magnitude * torch.sin(phase)
        kernel_re, kernel_im = torch.cos(fc * t), -torch.sin(fc * t)
        real = fb.sqrt() * (window_re * kernel_re - window_im * kernel_im)
        imag = fb.sqrt() * (window_re * kernel_im + window_im * kernel_re)
        weight = torch.cat((real, imag), dim=0)
        return weight / math.sqrt(n) if self.normalized else weight

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        out = F.linear(x, self.projection(x.shape[-1], x.dtype, x.device))
        return torch.stack(out.split(self.bins, dim=-1), dim=-1)

    def extra_repr(self) -> str:
        return f"bins={self.bins}, normalized={self.normalized}"
