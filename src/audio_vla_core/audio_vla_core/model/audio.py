"""AudioCLIP's ESResNeXt-FBSP audio head, and loading AudioCLIP's published weights into it.

Input convention: ``forward(wave)`` takes ``[B, T]`` floats in [-1, 1], the AudioChunk
convention where a sample ``w`` stands for the int16 value ``32768 * w``. AudioCLIP's head is
fed int16-range floats and rescales them with ``((x + 32768) * 2) / 65535 - 1``; this head
applies exactly that to ``32768 * w``, so ``forward(w)`` equals AudioCLIP's head on
``32768 * w`` (one channel; AudioCLIP would sum the pooled features of several channels
before ``fc``, Audio-VLA instead makes one token per channel).

Pipeline: frames (AudioCLIP's framing, periodic Blackman-Harris window, zero-padded to n_fft)
-> FBSP projection (1025 complex bins for n_fft 2048) -> power, values <= 0 set to 1e-18,
``10 * log10`` -> bins 0..1022 as three bands of 341 = the trunk's 3 input channels ->
ResNeXt-50 32x4d with an attention gate after each stage and after pooling -> ``fc`` (1024-d).
"""
from __future__ import annotations

from collections.abc import Mapping
from contextlib import AbstractContextManager, nullcontext
from pathlib import Path

import torch
import torch.nn.functional as F
from torch import nn

from audio_vla_core.model.config import AudioHeadConfig
from audio_vla_core.model.errors import CheckpointError
from audio_vla_core.model.fbsp import (
    FBSP,
    INT16_SCALE,
    audioclip_rescale,
    blackman_harris,
    frame_signal,
)
from audio_vla_core.model.resnext import EXPANSION, AttentionGate, init_weights, make_stage
from audio_vla_core.model.tensorfile import match_state, read_tensors

BANDS = 3
LOG10_FLOOR = 1e-18
# Attention gate kernels after stages 1-4 and after pooling: alternately along frequency / time.
GATE_KERNELS = ((3, 1), (1, 5), (3, 1), (1, 5), (3, 5))
AUDIOCLIP_PREFIX = "audio."


def _no_autocast(device: torch.device) -> AbstractContextManager:
    """Autocast switched off, where the device has autocast at all (not on meta)."""
    if torch.amp.is_autocast_available(device.type):
        return torch.autocast(device.type, enabled=False)
    return nullcontext()


class ESResNeXtFBSP(nn.Module):
    """AudioCLIP's audio head: ``[B, T]`` wave in [-1, 1] -> ``[B, embed_dim]`` (before L2 norm).

    Attribute names are AudioCLIP's (``fbsp``, ``conv1``, ``bn1``, ``layer1-4``, ``att1-5``,
    ``fc``), so its state dict loads with no renaming. The window is derived from
    ``win_length`` and is not part of the state dict.
    """

    def __init__(self, config: AudioHeadConfig) -> None:
        super().__init__()
        self.config = config
        self.fbsp = FBSP(config.bins, config.normalized)
        self.register_buffer("window", blackman_harris(config.win_length), persistent=False)
        self.conv1 = nn.Conv2d(BANDS, config.stem_width, 7, stride=2, padding=3, bias=False)
        self.bn1 = nn.BatchNorm2d(config.stem_width)
        widths = [config.stem_width] + [p * EXPANSION for p in config.planes]
        for i, (planes, blocks) in enumerate(zip(config.planes, config.blocks, strict=True)):
            self.add_module(f"layer{i + 1}", make_stage(
                widths[i], planes, blocks, 1 if i == 0 else 2, config.groups,
                config.width_per_group))
        # Gate i maps stage i's input width to its output width; att5 gates the pooled features.
        gate_widths = [*zip(widths, widths[1:], strict=False), (widths[-1], widths[-1])]
        for i, ((cin, cout), kernel) in enumerate(zip(gate_widths, GATE_KERNELS, strict=True)):
            self.add_module(f"att{i + 1}", AttentionGate(cin, cout, kernel))
        self.fc = nn.Linear(widths[-1], config.embed_dim)
        init_weights(self)

    @property
    def band_height(self) -> int:
        return self.config.bins // BANDS

    def log_power_bands(self, wave: torch.Tensor) -> torch.Tensor:
        """``[B, T]`` in [-1, 1] -> ``[B, 3, bins // 3, frames]`` log power in dB.

        Computed in the head's own precision (float32 unless cast), never under autocast.
        """
        cfg = self.config
        with _no_autocast(wave.device):
            x = audioclip_rescale(wave.to(self.window.dtype) * INT16_SCALE)
            frames = frame_signal(x, cfg.win_length, cfg.hop_length) * self.window
            pad = cfg.n_fft - cfg.win_length
            frames = F.pad(frames, (pad // 2, pad - pad // 2))
            spec = self.fbsp(frames)
            power = spec[..., 0] ** 2 + spec[..., 1] ** 2
            height = self.band_height
            power = power[..., : BANDS * height].transpose(-1, -2)
            power = power.reshape(wave.shape[0], BANDS, height, power.shape[-1])
            power = torch.where(power > 0.0, power, torch.full_like(power, LOG10_FLOOR))
            return 10.0 * torch.log10(power)

    def forward(self, wave: torch.Tensor) -> torch.Tensor:
        """Runs without autocast: the head is small (about 2 GFLOPs per chunk), and torch
        2.13's oneDNN bf16 convolutions are wrong on its one-frame-wide CPU feature maps."""
        with _no_autocast(wave.device):
            x = self.log_power_bands(wave)
            x = F.max_pool2d(F.relu(self.bn1(self.conv1(x))), 3, stride=2, padding=1)
            for i in range(1, 5):
                out = getattr(self, f"layer{i}")(x)
                x = out * getattr(self, f"att{i}")(x, out.shape[-2:])
            pooled = F.adaptive_avg_pool2d(x, 1)
            pooled = pooled * self.att5(x, pooled.shape[-2:])
            return self.fc(torch.flatten(pooled, 1))


def audioclip_state(tensors: Mapping[str, torch.Tensor], source: str) -> dict[str, torch.Tensor]:
    """The head's tensors from AudioCLIP's full checkpoint (``audio.*``) or its audio-only file.

    AudioCLIP's ``window`` buffer belongs to the window length it was saved with and is
    dropped; its FBSP ``bias`` is an empty placeholder and must stay empty.
    """
    if any(k.startswith(AUDIOCLIP_PREFIX) for k in tensors):
        state = {k[len(AUDIOCLIP_PREFIX):]: v for k, v in tensors.items()
                 if k.startswith(AUDIOCLIP_PREFIX)}
    else:
        state = dict(tensors)
    state.pop("window", None)
    bias = state.pop("fbsp.bias", None)
    if bias is not None and bias.numel():
        raise CheckpointError(
            f"{source}: fbsp.bias has {bias.numel()} values; AudioCLIP's head has no FBSP bias"
        )
    return state


def load_head_weights(head: ESResNeXtFBSP, path: str | Path) -> None:
    """Load AudioCLIP weights strictly: any missing, unexpected or reshaped key is an error."""
    state = audioclip_state(read_tensors(path, allow_torch_pickle=True), str(path))
    expected = {k: v.shape for k, v in head.state_dict().items()}
    match_state(expected, state, f"AudioCLIP checkpoint {path}")
    head.load_state_dict(state)


def load_audioclip_head(path: str | Path, hop_length: int = 561,
                        win_length: int = 1654) -> ESResNeXtFBSP:
    """AudioCLIP's audio head with its weights from ``path``, in eval mode.

    ``path`` is AudioCLIP's full checkpoint or its audio-only file, ``.pt`` (read with
    ``weights_only=True``) or ``.safetensors``. The defaults are AudioCLIP's framing;
    Audio-VLA runs the same weights with ``hop_length=256, win_length=1024``.
    """
    head = ESResNeXtFBSP(AudioHeadConfig(hop_length=hop_length, win_length=win_length))
    load_head_weights(head, path)
    return head.eval()
