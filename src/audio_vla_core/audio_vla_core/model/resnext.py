"""Building blocks of AudioCLIP's ResNeXt trunk: the bottleneck block and the attention gate.

Module and attribute names follow AudioCLIP's checkpoint layout (``conv1``, ``bn1``, ...,
``downsample.0/1``, ``conv_depth``, ``conv_point``, ``bn``) so its weights load strictly.
"""
from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

EXPANSION = 4


class Bottleneck(nn.Module):
    """ResNeXt bottleneck: 1x1 reduce, grouped 3x3 (carries the stride), 1x1 expand, residual."""

    def __init__(self, inplanes: int, planes: int, stride: int, groups: int,
                 width_per_group: int) -> None:
        super().__init__()
        width = int(planes * (width_per_group / 64.0)) * groups
        out = planes * EXPANSION
        self.conv1 = nn.Conv2d(inplanes, width, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(width)
        self.conv2 = nn.Conv2d(width, width, 3, stride=stride, padding=1, groups=groups, bias=False)
        self.bn2 = nn.BatchNorm2d(width)
        self.conv3 = nn.Conv2d(width, out, 1, bias=False)
        self.bn3 = nn.BatchNorm2d(out)
        self.downsample = None
        if stride != 1 or inplanes != out:
            self.downsample = nn.Sequential(
                nn.Conv2d(inplanes, out, 1, stride=stride, bias=False), nn.BatchNorm2d(out)
            )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        out = F.relu(self.bn1(self.conv1(x)))
        out = F.relu(self.bn2(self.conv2(out)))
        out = self.bn3(self.conv3(out))
        identity = x if self.downsample is None else self.downsample(x)
        return F.relu(out + identity)


class AttentionGate(nn.Module):
    """A sigmoid gate computed from a stage's input and multiplied onto the stage's output.

    The input is max-pooled to the output's size, then a depthwise conv (kernel along time or
    frequency), a pointwise conv to the output channels, BatchNorm and a sigmoid.
    """

    def __init__(self, in_channels: int, out_channels: int, kernel: tuple[int, int]) -> None:
        super().__init__()
        padding = (kernel[0] // 2, kernel[1] // 2)
        self.conv_depth = nn.Conv2d(in_channels, in_channels, kernel, padding=padding,
                                    groups=in_channels)
        self.conv_point = nn.Conv2d(in_channels, out_channels, 1)
        self.bn = nn.BatchNorm2d(out_channels)

    def forward(self, x: torch.Tensor, size: torch.Size) -> torch.Tensor:
        x = F.adaptive_max_pool2d(x, size)
        return torch.sigmoid(self.bn(self.conv_point(self.conv_depth(x))))


def make_stage(inplanes: int, planes: int, blocks: int, stride: int, groups: int,
               width_per_group: int) -> nn.Sequential:
    """One ResNeXt stage; only its first block changes stride and width."""
    layers = [Bottleneck(inplanes, planes, stride, groups, width_per_group)]
    layers += [Bottleneck(planes * EXPANSION, planes, 1, groups, width_per_group)
               for _ in range(blocks - 1)]
    return nn.Sequential(*layers)


def init_weights(module: nn.Module) -> None:
    """Kaiming-normal (fan-out) convolutions and unit BatchNorm, as AudioCLIP initialises."""
    for m in module.modules():
        if isinstance(m, nn.Conv2d):
            nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")
        elif isinstance(m, nn.BatchNorm2d):
            nn.init.ones_(m.weight)
            nn.init.zeros_(m.bias)
