"""Torch networks of seed 000: LSTM and Transformer sequence regressors and a feed-forward net,
and ``NumpyLSTM``, a numpy inference copy of trained ``LSTMNet`` s for low-latency control.

Every network maps a batch of windows (B, m+1, d) (oldest step first) to (B, o).
"""

from __future__ import annotations

import numpy as np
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


class NumpyLSTM:
    """K trained ``LSTMNet`` s of one shape (eval mode: no dropout) stacked for float32 numpy
    inference, the regressors' standardisation folded in: inputs and outputs are in training
    units (x_mean/x_std (d,), y_mean/y_std (o,) per model). Agrees with the torch nets to ~1e-7
    (float32 summation order; tests/agents/test_rscc.py checks 1e-5). Why: a single-command torch call costs ~0.1 ms of dispatch, and
    in a window whose history is fixed (RSCC's correction loop, eq. 8) only the newest step
    changes, so ``prefix`` runs the history once and ``last`` re-runs only the newest step.

    Gate rows i, f, o are prescaled by 1/2 so one tanh gives all four gates
    (sigmoid(x) = (1 + tanh(x / 2)) / 2)."""

    def __init__(self, nets, x_means, x_stds, y_means, y_stds):
        nets = list(nets)
        lstms = [n.lstm for n in nets]
        self.K, self.H, self.L = len(nets), lstms[0].hidden_size, lstms[0].num_layers
        if any((m.hidden_size, m.num_layers, m.input_size) != (self.H, self.L, lstms[0].input_size)
               for m in lstms):
            raise ValueError("NumpyLSTM stacks nets of one shape only")
        H = self.H
        half = np.ones(4 * H)
        half[:2 * H] = 0.5
        half[3 * H:] = 0.5  # torch gate order i, f, g, o
        self.Wi, self.Wh, self.b = [], [], []
        for layer in range(self.L):
            wi = np.stack([_np(getattr(m, f"weight_ih_l{layer}")) for m in lstms])
            wh = np.stack([_np(getattr(m, f"weight_hh_l{layer}")) for m in lstms])
            b = np.stack([_np(getattr(m, f"bias_ih_l{layer}"))
                          + _np(getattr(m, f"bias_hh_l{layer}")) for m in lstms])
            if layer == 0:  # (x - mean) / std folded into the first layer
                mu, sd = np.stack(x_means).astype(float), np.stack(x_stds).astype(float)
                b = b - np.einsum("kgd,kd->kg", wi / sd[:, None, :], mu)
                wi = wi / sd[:, None, :]
            self.Wi.append((wi * half[:, None]).astype(np.float32))
            self.Wh.append((wh * half[:, None]).astype(np.float32))
            self.b.append((b * half).astype(np.float32))
        ys, ym = np.stack(y_stds).astype(float), np.stack(y_means).astype(float)
        self.Wo = (np.stack([_np(n.head.weight) for n in nets]) * ys[:, :, None]).astype(np.float32)
        self.bo = np.stack([_np(n.head.bias) for n in nets]) * ys + ym  # float64

    def _cell(self, g, c):
        H = self.H
        t = np.tanh(g)
        s = 0.5 * t + 0.5
        c = s[..., H:2 * H] * c + s[..., :H] * t[..., 2 * H:3 * H]
        return s[..., 3 * H:] * np.tanh(c), c

    def forward(self, W) -> np.ndarray:
        """Outputs (K, n, o) for windows W (K, n, T, d) (oldest step first)."""
        x = np.asarray(W, np.float32)
        K, n, T, _ = x.shape
        for layer in range(self.L):
            gx = (np.matmul(x, self.Wi[layer].transpose(0, 2, 1)[:, None])
                  + self.b[layer][:, None, None])
            h = np.zeros((K, n, self.H), np.float32)
            c = np.zeros_like(h)
            outs = []
            for t in range(T):
                g = gx[:, :, t] + (np.matmul(h, self.Wh[layer].transpose(0, 2, 1)) if t else 0.0)
                h, c = self._cell(g, c)
                outs.append(h)
            x = np.stack(outs, axis=2)
        return np.matmul(h, self.Wo.transpose(0, 2, 1)).astype(float) + self.bo[:, None]

    def prefix(self, seq) -> list:
        """Run the history seq (K, m, d) (oldest first; m may be 0) from the zero state; returns
        per layer (Wh h + b, c) (K, 4H) and (K, H), what the newest step starts from."""
        x = np.asarray(seq, np.float32)
        K, m = x.shape[:2]
        state = []
        for layer in range(self.L):
            h = np.zeros((K, self.H), np.float32)
            c = np.zeros_like(h)
            if m:
                gx = np.matmul(x, self.Wi[layer].transpose(0, 2, 1)) + self.b[layer][:, None]
                outs = []
                for t in range(m):
                    g = gx[:, t] + (np.matmul(self.Wh[layer], h[..., None])[..., 0] if t else 0.0)
                    h, c = self._cell(g, c)
                    outs.append(h)
                x = np.stack(outs, axis=1)
                pre = np.matmul(self.Wh[layer], h[..., None])[..., 0] + self.b[layer]
            else:
                pre = self.b[layer]
            state.append((pre, c))
        return state

    def last(self, x, state) -> np.ndarray:
        """Outputs (K, o) (float64) for the newest inputs x (K, d) after ``prefix``'s state."""
        h = np.asarray(x, np.float32)
        for layer, (pre, c) in enumerate(state):
            h, _ = self._cell(np.matmul(self.Wi[layer], h[..., None])[..., 0] + pre, c)
        return np.matmul(self.Wo, h[..., None])[..., 0] + self.bo


def _np(t: torch.Tensor) -> np.ndarray:
    return t.detach().cpu().double().numpy()


__all__ = ["LSTMNet", "TransformerNet", "MLPNet", "NumpyLSTM"]
