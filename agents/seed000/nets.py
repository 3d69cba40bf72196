"""Torch networks of seed 000: LSTM and Transformer sequence regressors and a feed-forward net.

Every network maps a batch of windows (B, m+1, d) (oldest step first) to (B, o).
"""

from __future__ import annotations

import torch
from torch import nn


class LSTMNet(nn.Module):
    """Stacked LSTM (dropout between layers) whose last hidden state feeds a linear head."""

    def __init__(self, d_in: int, d_out: int, hidden: int = 128, layers: int = 2,
                 dropout: float = 0.15):
        super().__init__()
        self.lstm = nn.LSTM(d_in, hidden, num_layers=layers, batch_first=True,
                            dropout=dropout if layers > 1 else 0.0)
        self.drop = nn.Dropout(dropout)
        self.head = nn.Linear(hidden, d_out)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        out, _ = self.lstm(x)
        return self.head(self.drop(out[:, -1]))


class TransformerNet(nn.Module):
    """Linear embedding + learned positional embedding + Transformer encoder; the output token
    of the newest step feeds a linear head."""

    def __init__(self, d_in: int, d_out: int, window: int, d_model: int = 256, layers: int = 2,
                 heads: int = 4, dim_feedforward: int = 512, dropout: float = 0.15):
        super().__init__()
        self.embed = nn.Linear(d_in, d_model)
        self.pos = nn.Parameter(torch.zeros(1, window, d_model))
        nn.init.normal_(self.pos, std=0.02)
        layer = nn.TransformerEncoderLayer(d_model, heads, dim_feedforward, dropout,
                                           batch_first=True, norm_first=True)
        self.encoder = nn.TransformerEncoder(layer, layers, enable_nested_tensor=False)
        self.norm = nn.LayerNorm(d_model)
        self.head = nn.Linear(d_model, d_out)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = self.embed(x) + self.pos[:, : x.shape[1]]
        h = self.encoder(h)
        return self.head(self.norm(h[:, -1]))


class MLPNet(nn.Module):
    """Feed-forward net on the flattened window."""

    def __init__(self, d_in: int, d_out: int, hidden=(64, 64), activation: str = "tanh",
                 dropout: float = 0.0):
        super().__init__()
        act = {"tanh": nn.Tanh, "relu": nn.ReLU}[activation]
        layers, d = [], d_in
        for h in hidden:
            layers += [nn.Linear(d, int(h)), act()]
            if dropout > 0:
                layers.append(nn.Dropout(dropout))
            d = int(h)
        layers.append(nn.Linear(d, d_out))
        self.net = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x.reshape(x.shape[0], -1))


__all__ = ["LSTMNet", "TransformerNet", "MLPNet"]
