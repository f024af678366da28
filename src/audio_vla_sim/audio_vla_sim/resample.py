"""Band-limited resampling (polyphase windowed-sinc interpolation), numpy only.

``resample(x, ratio)`` returns ``x`` at ``ratio`` times its sample rate (48 kHz -> 44.1 kHz is
ratio 147/160; a pitch shift up by a factor p is ratio 1/p played at the original rate). Each
output sample is the input convolved with a Kaiser-windowed sinc whose cut-off is ``rolloff`` of
the lower of the two Nyquist frequencies, so downsampling does not alias; ``half_width`` zero
crossings each side (0.9 and 24: flat to ~19 kHz at 44.1 kHz, > 60 dB down by 22 kHz).

The ratio is taken as a fraction L/M (denominator up to 1000): output sample n sits at input
position n*M/L, so only L distinct fractional offsets occur and the filter is computed once per
offset (the polyphase form), then applied as one gather and one multiply-add per block.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

_CHUNK = 8192  # output samples computed per block (bounds the temporary matrices)


def resample(x: np.ndarray, ratio: float, half_width: int = 24, beta: float = 8.6,
             rolloff: float = 0.9) -> np.ndarray:
    """``x`` (frames, or frames x channels) resampled by ``ratio`` = new rate / old rate."""
    if ratio <= 0 or not np.isfinite(ratio):
        raise ValueError(f"resampling ratio must be a positive number, got {ratio}")
    frac = Fraction(ratio).limit_denominator(1000)
    up, down = frac.numerator, frac.denominator
    x = np.asarray(x, dtype=np.float64)
    mono = x.ndim == 1
    if mono:
        x = x[:, None]
    n_in = x.shape[0]
    n_out = n_in * up // down
    if n_out == 0:
        return np.zeros((0,) if mono else (0, x.shape[1]), dtype=np.float32)
    cutoff = rolloff * min(1.0, up / down)  # of the input's Nyquist
    width = int(np.ceil(half_width / cutoff))
    taps = np.arange(-width + 1, width + 1)
    # One filter per fractional offset p/up of the output position past an input sample.
    dist = np.arange(up)[:, None] / up - taps[None, :]
    window = np.i0(beta * np.sqrt(np.clip(1.0 - (dist / width) ** 2, 0.0, 1.0))) / np.i0(beta)
    filters = cutoff * np.sinc(cutoff * dist) * window
    padded = np.concatenate([np.zeros((width, x.shape[1])), x, np.zeros((width + 1, x.shape[1]))])
    out = np.empty((n_out, x.shape[1]))
    for start in range(0, n_out, _CHUNK):
        n = np.arange(start, min(start + _CHUNK, n_out))
        base, phase = np.divmod(n * down, up)
        idx = base[:, None] + taps[None, :] + width
        out[start:start + len(n)] = np.einsum("nk,nkc->nc", filters[phase], padded[idx])
    out = out.astype(np.float32)
    return out[:, 0] if mono else out
