"""Small MLPs around the backbone: the audio and proprio projectors and the action head."""
from __future__ import annotations

import torch
from torch import nn


class MLP(nn.Sequential):
    """``layers`` linear layers with GELU between them (none after the last)."""

    def __init__(self, in_dim: int, hidden_dim: int, out_dim: int, layers: int) -> None:
        dims = [in_dim] + [hidden_dim] * (layers - 1) + [out_dim]
        modules: list[nn.Module] = []
        for i, (a, b) in enumerate(zip(dims[:-1], dims[1:], strict=True)):
            if i:
                modules.append(nn.GELU())
            modules.append(nn.Linear(a, b))
        super().__init__(*modules)


class ActionHead(nn.Module):
    """Hidden states of the K*D action tokens -> K x D actions in [-1, 1].

    As in OpenVLA-OFT, the D token states of one chunk step are concatenated and an MLP
    regresses that step's D values; tanh bounds them to the normalised range.
    """

    def __init__(self, hidden_size: int, action_dim: int) -> None:
        super().__init__()
        self.action_dim = action_dim
        self.norm = nn.LayerNorm(action_dim * hidden_size)
        self.mlp = MLP(action_dim * hidden_size, hidden_size, action_dim, layers=3)

    def forward(self, hidden: torch.Tensor) -> torch.Tensor:
        steps = hidden.reshape(hidden.shape[0], -1, self.action_dim * hidden.shape[-1])
        return torch.tanh(self.mlp(self.norm(steps)))
