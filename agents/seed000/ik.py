"""Sequence IK of seed 000 (Sec. IV-A, eq. 3) and the monolithic two-segment LSTM (Sec. V-A3).

``SequenceIK`` maps a window of task-space inputs to chamber pressures (bar):
q_k = L(U_k, U_{k-1}, ..., U_{k-m}) with U per eq. (2) (``input="U"``) or X per eq. (1)
(``input="X"``), positions in mm relative to the rest pose. ``arch="lstm"`` (2 layers, hidden
128) or ``"transformer"`` (2 layers, d_model 256, 4 heads), trained with Adam, batch 32, dropout
0.15, lr 1e-4, weight decay 1e-5 on a trajectory-wise 90:10 split (Sec. V-B); the best
validation epoch is kept.

Deployment: ``predict_path(targets)`` takes the commanded targets in order (T, 2) mm relative to
rest (``to_rel`` converts measured positions) and returns pressures (T, nu) clipped to
[0, p_max]; each window's history is the previous targets, the robot resting before the first.
"""

from __future__ import annotations

import numpy as np
import torch

from ..common.data import make_windows, path_windows, settle
from ..common.estimator import WindowRegressor
from ..common.training import torch_threads, train_regressor
from .cc import Geometry
from .nets import LSTMNet, TransformerNet
from .segments import active_segments, segment_states


class IKMixin:
    """Log handling shared by the IK estimators: ``role``/``chambers`` select the tracked point
    and the commands, ``input``/``m`` the windows; learned ``rest_`` {role: (3,) mm}."""

    def _dataset_states(self, st):
        role = self.role or list(st.pos)[-1]
        if role not in st.pos:
            raise ValueError(f"role {role!r} not tracked; the log has {list(st.pos)}")
        self.role_ = role
        return st.rel(role)[:, None, :2]

    def _dataset(self, logs):
        st = settle(logs, traj_len=self.traj_len)
        states = self._dataset_states(st)
        ch = list(range(st.u.shape[1])) if self.chambers is None else list(self.chambers)
        self.chambers_ = np.array(ch, int)
        self.rest_ = {r: v.copy() for r, v in st.rest.items()}
        W, Y, G, _ = make_windows(states, st.u[:, ch], st.traj, self.m, self.input)
        return W, Y, G, st.provenance()

    def to_rel(self, pos) -> np.ndarray:
        """Measured positions (..., 3) or (..., 2) mm of the trained role -> (..., 2) mm from
        rest (the model's input frame)."""
        self._check_fitted()
        if not hasattr(self, "rest_"):
            raise ValueError("fitted on arrays: no rest pose known; pass relative targets")
        pos = np.asarray(pos, float)
        return pos[..., :2] - self.rest_[self.role_][:2]

    def predict_path(self, targets, history=None) -> np.ndarray:
        """Pressures (T, nu) bar in [0, p_max] for targets (T, S, 2) or (T, 2) mm from rest;
        ``history``: earlier targets (oldest first), else the robot starts at rest."""
        self._check_fitted()
        W = path_windows(targets, self.m, self.input, history)
        return np.clip(self.predict(W), 0.0, self.p_max)


class SequenceIK(IKMixin, WindowRegressor):
    """LSTM/Transformer IK on windows of m+1 inputs (eq. 3). Parameters: ``arch`` "lstm" |
    "transformer"; ``input`` "U" | "X"; ``m`` history (steps); ``hidden_size``/``n_layers``
    (LSTM); ``d_model``/``n_heads``/``dim_feedforward``/``n_layers`` (Transformer); training
    ``lr``, ``weight_decay``, ``batch_size``, ``epochs``, ``dropout``, ``val_fraction``;
    ``traj_len`` commands per trajectory for the split; ``p_max`` (bar) clip of deployed
    pressures; ``random_state``; ``verbose`` (rich progress bar)."""

    def __init__(self, arch: str = "lstm", input: str = "U", m: int = 2, hidden_size: int = 128,
                 n_layers: int = 2, d_model: int = 256, n_heads: int = 4,
                 dim_feedforward: int = 512, dropout: float = 0.15, lr: float = 1e-4,
                 weight_decay: float = 1e-5, batch_size: int = 32, epochs: int = 300,
                 val_fraction: float = 0.1, traj_len: int = 50, role: str | None = None,
                 chambers=None, p_max: float = 1.8, random_state: int | None = 0,
                 verbose: bool = True):
        self.arch = arch
        self.input = input
        self.m = m
        self.hidden_size = hidden_size
        self.n_layers = n_layers
        self.d_model = d_model
        self.n_heads = n_heads
        self.dim_feedforward = dim_feedforward
        self.dropout = dropout
        self.lr = lr
        self.weight_decay = weight_decay
        self.batch_size = batch_size
        self.epochs = epochs
        self.val_fraction = val_fraction
        self.traj_len = traj_len
        self.role = role
        self.chambers = chambers
        self.p_max = p_max
        self.random_state = random_state
        self.verbose = verbose

    def _make_net(self) -> torch.nn.Module:
        if self.arch == "lstm":
            return LSTMNet(self.n_features_in_, self.n_outputs_, self.hidden_size, self.n_layers,
                           self.dropout)
        if self.arch == "transformer":
            return TransformerNet(self.n_features_in_, self.n_outputs_, self.window_,
                                  self.d_model, self.n_layers, self.n_heads,
                                  self.dim_feedforward, self.dropout)
        raise ValueError(f"arch must be 'lstm' or 'transformer', got {self.arch!r}")

    def _fit_core(self, Wtr, Ytr, Wva, Yva, rng) -> None:
        if self.input not in ("U", "X"):
            raise ValueError(f"input must be 'U' or 'X', got {self.input!r}")
        self.net_ = self._make_net()
        self.history_ = train_regressor(
            self.net_, Wtr, Ytr, Wva, Yva, epochs=self.epochs, batch_size=self.batch_size,
            lr=self.lr, weight_decay=self.weight_decay, rng=rng, verbose=self.verbose,
            desc=f"{type(self).__name__} {self.arch} {self.input} m={self.m}")

    def _rebuild(self) -> None:
        self.net_ = self._make_net()

    def _predict_core(self, W) -> np.ndarray:
        self.net_.eval()
        with torch.no_grad(), torch_threads(1):
            return self.net_(torch.as_tensor(W, dtype=torch.float32)).double().numpy()


class MonolithicLSTM(SequenceIK):
    """The monolithic two-segment IK L_{1,2}: R^{16(m+1)} -> R^6 (Sec. V-A3): one LSTM (3
    layers, hidden 128) on windows of [U_1,k, U_2,k], s1 in the base frame and s2 in the
    proximal tip frame (``segments.segment_states``), predicting all six pressures. Fitted on
    two-segment logs; ``predict_path`` takes Z (T, 4) = (x1, y1, x2, y2) mm or (T, 2, 2).
    ``geometry`` = (L1, L2, c) mm for the proximal tip rotation estimate."""

    def __init__(self, arch: str = "lstm", input: str = "U", m: int = 2, hidden_size: int = 128,
                 n_layers: int = 3, d_model: int = 256, n_heads: int = 4,
                 dim_feedforward: int = 512, dropout: float = 0.15, lr: float = 1e-4,
                 weight_decay: float = 1e-5, batch_size: int = 32, epochs: int = 300,
                 val_fraction: float = 0.1, traj_len: int = 50, role: str | None = None,
                 chambers=None, p_max: float = 1.8, random_state: int | None = 0,
                 verbose: bool = True, geometry=(22.0, 22.0, 3.0)):
        super().__init__(arch, input, m, hidden_size, n_layers, d_model, n_heads,
                         dim_feedforward, dropout, lr, weight_decay, batch_size, epochs,
                         val_fraction, traj_len, role, chambers, p_max, random_state, verbose)
        self.geometry = geometry

    def _dataset_states(self, st):
        s1, s2 = segment_states(st, Geometry(*self.geometry))
        self.role_ = "distal_tip"
        self.segments_active_ = np.array(active_segments(st.u), int)
        return np.stack([s1, s2], axis=1)

    def predict_path(self, targets, history=None) -> np.ndarray:
        targets = np.asarray(targets, float)
        if targets.ndim == 2 and targets.shape[1] == 4:
            targets = targets.reshape(-1, 2, 2)
        if history is not None and len(history):
            history = np.asarray(history, float).reshape(-1, 2, 2)
        return super().predict_path(targets, history)


__all__ = ["SequenceIK", "MonolithicLSTM", "IKMixin"]
