"""An independent reference for AudioCLIP's audio head, written from its published facts.

The front end is numpy (float64): int16-range rescaling, framing with symmetric zero padding,
periodic Blackman-Harris window, zero padding to n_fft, the FBSP formula, power with a 1e-18
floor, 10*log10, bins 0..1022 as three bands of 341. The trunk is torch.nn.functional over a
state dict in AudioCLIP's key layout: ResNeXt-50 32x4d with a sigmoid gate after each stage
and after pooling. The state-dict builder produces that layout from the architecture alone.
"""
from __future__ import annotations

import math

import numpy as np
import torch
import torch.nn.functional as F

BLOCKS = (3, 4, 6, 3)
PLANES = (64, 128, 256, 512)
GROUPS = 32
GATE_KERNELS = ((3, 1), (1, 5), (3, 1), (1, 5), (3, 5))


def blackman_harris(n: int) -> np.ndarray:
    k = np.arange(n)
    return (0.35875 - 0.48829 * np.cos(2 * np.pi * k / n) + 0.14128 * np.cos(4 * np.pi * k / n)
            - 0.01168 * np.cos(6 * np.pi * k / n))


def projection(m: np.ndarray, fb: np.ndarray, fc: np.ndarray, n: int,
               normalized: bool) -> np.ndarray:
    """W[k, j] = sqrt(fb) * sinc(fb t / (m + eps)) ** m * exp(-i fc t) (complex power)."""
    t = np.pi * np.linspace(-1.0, 1.0, n) + 1e-8
    arg = fb[:, None] * t[None] / (m[:, None] + 1e-8)
    with np.errstate(invalid="ignore", divide="ignore"):
        sinc = np.where(arg == 0, 1.0, np.sin(arg) / arg)
    weights = (np.sqrt(fb)[:, None] * sinc.astype(np.complex128) ** m[:, None]
               * np.exp(-1j * fc[:, None] * t[None]))
    return weights / np.sqrt(n) if normalized else weights


def log_power_bands(wave: np.ndarray, state: dict[str, torch.Tensor], *, n_fft: int = 2048,
                    hop: int, win: int) -> np.ndarray:
    """``[T]`` wave in [-1, 1] -> ``[3, 341, frames]`` dB, for the FBSP parameters in ``state``."""
    x = ((np.asarray(wave, np.float64) * 32768.0 + 32768.0) * 2.0) / 65535.0 - 1.0
    frames = 1 if len(x) <= win else 1 + math.ceil((len(x) - win) / hop)
    pad = (frames - 1) * hop + win - len(x)
    x = np.concatenate([np.zeros(pad // 2), x, np.zeros(pad - pad // 2)])
    window = blackman_harris(win).astype(np.float32)  # AudioCLIP stores it in float32
    framed = np.stack([x[i * hop: i * hop + win] for i in range(frames)]) * window
    framed = np.pad(framed, ((0, 0), ((n_fft - win) // 2, n_fft - win - (n_fft - win) // 2)))
    m, fb, fc = (state[k].double().numpy() for k in ("fbsp.m", "fbsp.fb", "fbsp.fc"))
    power = np.abs(framed @ projection(m, fb, fc, n_fft, normalized=True).T) ** 2  # [F, bins]
    power = np.where(power > 0, power, 1e-18)
    db = 10 * np.log10(power)
    return np.stack([db[:, 341 * band: 341 * (band + 1)].T for band in range(3)])


def _conv_entries(state: dict, name: str, shape: tuple[int, ...], gen: torch.Generator,
                  bias: bool = False) -> None:
    fan_out = shape[0] * math.prod(shape[2:])
    state[f"{name}.weight"] = torch.randn(shape, generator=gen) * math.sqrt(2.0 / fan_out)
    if bias:
        state[f"{name}.bias"] = 0.1 * torch.randn(shape[0], generator=gen)


def _bn_entries(state: dict, name: str, channels: int, gen: torch.Generator) -> None:
    state[f"{name}.weight"] = 1 + 0.1 * torch.randn(channels, generator=gen)
    state[f"{name}.bias"] = 0.1 * torch.randn(channels, generator=gen)
    state[f"{name}.running_mean"] = 0.5 * torch.randn(channels, generator=gen)
    state[f"{name}.running_var"] = 0.5 + 2 * torch.rand(channels, generator=gen)
    state[f"{name}.num_batches_tracked"] = torch.tensor(1000)


def audioclip_audio_state(seed: int = 0, saved_win_length: int = 1654) -> dict[str, torch.Tensor]:
    """Random weights for AudioCLIP's audio head, keyed as its audio-only file is."""
    gen = torch.Generator().manual_seed(seed)
    bins = 1025
    state: dict[str, torch.Tensor] = {
        "fbsp.m": 0.5 + 1.5 * torch.rand(bins, generator=gen),
        "fbsp.fb": 0.5 + 1.5 * torch.rand(bins, generator=gen),
        "fbsp.fc": torch.arange(bins, dtype=torch.float32) + 0.3 * torch.randn(bins, generator=gen),
        "fbsp.bias": torch.empty(0),
        "window": torch.from_numpy(blackman_harris(saved_win_length)).float(),
    }
    _conv_entries(state, "conv1", (64, 3, 7, 7), gen)
    _bn_entries(state, "bn1", 64, gen)
    inplanes = 64
    for stage, (blocks, planes) in enumerate(zip(BLOCKS, PLANES, strict=True), start=1):
        width, out = planes * 2, planes * 4  # int(planes * 4 / 64) * 32, expansion 4
        for b in range(blocks):
            p = f"layer{stage}.{b}"
            _conv_entries(state, f"{p}.conv1", (width, inplanes if b == 0 else out, 1, 1), gen)
            _bn_entries(state, f"{p}.bn1", width, gen)
            _conv_entries(state, f"{p}.conv2", (width, width // GROUPS, 3, 3), gen)
            _bn_entries(state, f"{p}.bn2", width, gen)
            _conv_entries(state, f"{p}.conv3", (out, width, 1, 1), gen)
            _bn_entries(state, f"{p}.bn3", out, gen)
            if b == 0:
                _conv_entries(state, f"{p}.downsample.0", (out, inplanes, 1, 1), gen)
                _bn_entries(state, f"{p}.downsample.1", out, gen)
        _gate_entries(state, f"att{stage}", inplanes, out, GATE_KERNELS[stage - 1], gen)
        inplanes = out
    _gate_entries(state, "att5", inplanes, inplanes, GATE_KERNELS[4], gen)
    state["fc.weight"] = torch.randn(1024, inplanes, generator=gen) / math.sqrt(inplanes)
    state["fc.bias"] = 0.1 * torch.randn(1024, generator=gen)
    return state


def _gate_entries(state: dict, name: str, cin: int, cout: int, kernel: tuple[int, int],
                  gen: torch.Generator) -> None:
    _conv_entries(state, f"{name}.conv_depth", (cin, 1, *kernel), gen, bias=True)
    _conv_entries(state, f"{name}.conv_point", (cout, cin, 1, 1), gen, bias=True)
    _bn_entries(state, f"{name}.bn", cout, gen)


def _bn(x: torch.Tensor, s: dict, name: str) -> torch.Tensor:
    return F.batch_norm(x, s[f"{name}.running_mean"], s[f"{name}.running_var"],
                        s[f"{name}.weight"], s[f"{name}.bias"], training=False, eps=1e-5)


def _gate(x: torch.Tensor, size: torch.Size, s: dict, name: str) -> torch.Tensor:
    kernel = s[f"{name}.conv_depth.weight"].shape[-2:]
    x = F.adaptive_max_pool2d(x, size)
    x = F.conv2d(x, s[f"{name}.conv_depth.weight"], s[f"{name}.conv_depth.bias"],
                 padding=(kernel[0] // 2, kernel[1] // 2), groups=x.shape[1])
    x = F.conv2d(x, s[f"{name}.conv_point.weight"], s[f"{name}.conv_point.bias"])
    return torch.sigmoid(_bn(x, s, f"{name}.bn"))


def trunk(bands: torch.Tensor, s: dict[str, torch.Tensor]) -> torch.Tensor:
    """``[B, 3, 341, F]`` dB -> ``[B, 1024]``, functionally from an AudioCLIP-layout state."""
    x = F.relu(_bn(F.conv2d(bands, s["conv1.weight"], stride=2, padding=3), s, "bn1"))
    x = F.max_pool2d(x, 3, stride=2, padding=1)
    for stage, blocks in enumerate(BLOCKS, start=1):
        gate_input = x
        for b in range(blocks):
            p = f"layer{stage}.{b}"
            stride = 2 if (b == 0 and stage > 1) else 1
            out = F.relu(_bn(F.conv2d(x, s[f"{p}.conv1.weight"]), s, f"{p}.bn1"))
            out = F.relu(_bn(F.conv2d(out, s[f"{p}.conv2.weight"], stride=stride, padding=1,
                                      groups=GROUPS), s, f"{p}.bn2"))
            out = _bn(F.conv2d(out, s[f"{p}.conv3.weight"]), s, f"{p}.bn3")
            identity = x if b else _bn(F.conv2d(x, s[f"{p}.downsample.0.weight"], stride=stride),
                                       s, f"{p}.downsample.1")
            x = F.relu(out + identity)
        x = x * _gate(gate_input, x.shape[-2:], s, f"att{stage}")
    pooled = x.mean(dim=(-2, -1), keepdim=True) * _gate(x, torch.Size((1, 1)), s, "att5")
    return F.linear(pooled.flatten(1), s["fc.weight"], s["fc.bias"])
