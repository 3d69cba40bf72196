"""Networks of seed 002 (Liu et al., Sec. III-D): GRU + 1-D convolution (the proposed model),
LSTM + 1-D convolution and the MLP 128-64-32-8 baselines.

Every net maps a batch of standardised feature vectors (n, d) to (n, 2). The paper feeds the
three inputs (X, Y, M) "to the GRU layer" without a time axis; here they form a sequence of
length one (the state starts at zero), the GRU's 1 x 40 output is read as a one-channel signal
of length 40 by a Conv1d (kernel 3, same padding: a "1 x 40 weighted vector"), and a dense
linear layer gives the two outputs.
"""

from __future__ import annotations

import torch
from torch import nn


class RecurrentConvNet(nn.Module):
    """cell "gru" | "lstm": recurrent layer (hidden units) -> Conv1d(1, 1, kernel) -> Linear."""

    def __init__(self, n_in: int, n_out: int = 2, hidden: int = 40, kernel_size: int = 3,
                 cell: str = "gru"):
        super().__init__()
        if cell not in ("gru", "lstm"):
            raise ValueError(f"cell must be 'gru' or 'lstm', got {cell!r}")
        if kernel_size < 1 or kernel_size % 2 == 0:
            raise ValueError(f"kernel_size must be odd and >= 1, got {kernel_size}")
        rnn = nn.GRU if cell == "gru" else nn.LSTM
        self.rnn = rnn(n_in, hidden, batch_first=True)
        self.conv = nn.Conv1d(1, 1, kernel_size, padding=kernel_size // 2)
        self.out = nn.Linear(hidden, n_out)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h, _ = self.rnn(x.unsqueeze(1))          # (n, 1, hidden): a sequence of one step
        z = self.conv(h)                          # (n, 1, hidden): channels = 1
        return self.out(z.squeeze(1))


class MLPNet(nn.Module):
    """Dense layers of ``hidden`` widths (paper: 128, 64, 32, 8) with ReLU, then linear."""

    def __init__(self, n_in: int, n_out: int = 2, hidden=(128, 64, 32, 8)):
        super().__init__()
        layers, d = [], n_in
        for h in hidden:
            layers += [nn.Linear(d, int(h)), nn.ReLU()]
            d = int(h)
        layers.append(nn.Linear(d, n_out))
        self.net = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)


__all__ = ["RecurrentConvNet", "MLPNet"]
