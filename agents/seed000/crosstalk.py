"""Crosstalk predictor of seed 000 (eq. 7): eta_j,k = X_j(q_i,k, q_i,k-1, ..., q_i,k-m), i != j.

An LSTM (2 layers, hidden 128, same training recipe as the IK models) from the neighbour's last
m+1 pressure commands (bar) to the planar crosstalk offset (mm) of segment j (Sec. III-B):

- ``case="p2d"``: proximal pressures -> eta_2, the distal tip's offset in the proximal tip frame
  (trained on logs where only the proximal segment is actuated);
- ``case="d2p"``: distal pressures -> eta_1, the proximal tip's offset in the base frame
  (trained on logs where only the distal segment is actuated).
"""

from __future__ import annotations

import numpy as np
import torch

from ..common.data import make_windows, path_windows, settle
from ..common.estimator import WindowRegressor
from ..common.training import torch_threads, train_regressor
from .cc import Geometry
from .nets import LSTMNet
from .segments import active_segments, segment_states

CASES = {"p2d": (0, 1), "d2p": (1, 0)}  # case -> (actuated segment i, disturbed segment j)


class CrosstalkPredictor(WindowRegressor):
    """Eq. (7). ``case`` "p2d" | "d2p"; ``m`` pressure history (steps); LSTM ``hidden_size``,
    ``n_layers``, ``dropout``; training ``lr``, ``weight_decay``, ``batch_size``, ``epochs``,
    ``val_fraction``, ``traj_len``; ``geometry`` (L1, L2, c) mm for the frame of eta_2."""

    def __init__(self, case: str = "p2d", m: int = 2, hidden_size: int = 128, n_layers: int = 2,
                 dropout: float = 0.15, lr: float = 1e-4, weight_decay: float = 1e-5,
                 batch_size: int = 32, epochs: int = 300, val_fraction: float = 0.1,
                 traj_len: int = 50, geometry=(22.0, 22.0, 3.0), random_state: int | None = 0,
                 verbose: bool = True):
        self.case = case
        self.m = m
        self.hidden_size = hidden_size
        self.n_layers = n_layers
        self.dropout = dropout
        self.lr = lr
        self.weight_decay = weight_decay
        self.batch_size = batch_size
        self.epochs = epochs
        self.val_fraction = val_fraction
        self.traj_len = traj_len
        self.geometry = geometry
        self.random_state = random_state
        self.verbose = verbose

    def _case(self) -> tuple[int, int]:
        if self.case not in CASES:
            raise ValueError(f"case must be one of {sorted(CASES)}, got {self.case!r}")
        return CASES[self.case]

    def _dataset(self, logs):
        i, j = self._case()
        st = settle(logs, traj_len=self.traj_len)
        act = active_segments(st.u)
        if act != [i]:
            raise ValueError(f"case {self.case!r} needs logs in which only segment {i + 1} is "
                             f"actuated; segments {[a + 1 for a in act]} are")
        s = segment_states(st, Geometry(*self.geometry))
        W, Y, G, _ = make_windows(st.u[:, 3 * i:3 * i + 3], s[j], st.traj, self.m, "raw")
        return W, Y, G, st.provenance()

    def _rebuild(self) -> None:
        self.net_ = LSTMNet(self.n_features_in_, self.n_outputs_, self.hidden_size,
                            self.n_layers, self.dropout)

    def _fit_core(self, Wtr, Ytr, Wva, Yva, rng) -> None:
        self._case()
        self._rebuild()
        self.history_ = train_regressor(self.net_, Wtr, Ytr, Wva, Yva, epochs=self.epochs,
                                        batch_size=self.batch_size, lr=self.lr,
                                        weight_decay=self.weight_decay, rng=rng,
                                        verbose=self.verbose, desc=f"crosstalk {self.case}")

    def _predict_core(self, W) -> np.ndarray:
        self.net_.eval()
        with torch.no_grad(), torch_threads(1):
            return self.net_(torch.as_tensor(W, dtype=torch.float32)).double().numpy()

    def predict_path(self, q, history=None) -> np.ndarray:
        """Offsets (T, 2) mm for the neighbour's pressures q (T, 3) bar in order; ``history``:
        earlier pressures (oldest first), else zero (vented) before the first."""
        return self.predict(path_windows(np.asarray(q, float), self.m, "raw", history))


__all__ = ["CrosstalkPredictor", "CASES"]
