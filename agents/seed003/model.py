"""Seed 003 (Truby et al., kirigami-sensorised trunk arm) configuration estimators.

From the 12 strip voltages v (V) to the 9 configuration parameters q = (Delta_x, Delta_y,
delta_L) of the three segments (reported in mm; Algorithm 1 of the seed applied to the logged
motion-capture poses, ``softenvs.robots.trunk_arm.configuration``).

* ``Arch1`` (quasi-static, q~ = iota(v)): MLP 12 -> h1 -> h2 -> 9 (tanh) on each sample, then a
  first-order low-pass filter (cutoff ``cutoff_hz``) on each predicted channel along time.
* ``Arch2`` (dynamic): LSTM (``hidden`` states) -> dropout (``dropout``) -> fully connected 9,
  sequence to sequence; trained on chunks of ``chunk`` samples, run over whole logs.

Both: inputs and targets standardised, Adam with L2 regularisation (``weight_decay``), the best
validation epoch kept (the paper: max 1000 epochs, early stopping with patience 20).
``fit(train_logs, val_logs=None)`` takes a TrunkLog or a list (each log a separate sequence), or
arrays ``fit([V (T, 12), ...], [Q (T, 9) mm, ...])``; ``predict(log | V | [V, ...])`` returns
(T, 9) mm (a list for a list).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from softenvs.logs import Log
from softenvs.robots.trunk_arm import spec as tspec
from softenvs.robots.trunk_arm.configuration import configuration_from_poses

from ..common.base import BaseEstimator, seeded
from ..common.training import torch_threads, train_regressor

N_IN, N_OUT = 12, 9


def _quat_to_R(q: np.ndarray) -> np.ndarray:
    w, x, y, z = np.moveaxis(np.asarray(q, float), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def log_arrays(log, robot: tspec.RobotSpec | None = None) -> tuple[np.ndarray, np.ndarray, float]:
    """(V (T, 12) V, Q (T, 9) mm, sample period s) of a TrunkLog: q by Algorithm 1 from the
    logged (noisy) tip positions and orientations, as the seed extracts it from motion capture."""
    if not isinstance(log, Log) or not hasattr(log, "voltage"):
        raise ValueError("expected a TrunkLog (softenvs.robots.trunk_arm.logfile)")
    robot = robot or tspec.RobotSpec()
    roles = list(log.roles)
    T = np.zeros((len(log.t), len(roles), 4, 4))
    for i, r in enumerate(roles):
        T[:, i, :3, :3] = _quat_to_R(log.quat[r])
        T[:, i, :3, 3] = np.asarray(log.pos[r], float) * 1e-3
        T[:, i, 3, 3] = 1.0
    q = configuration_from_poses(T, robot.L0, robot.d) * 1e3
    dt = float(np.median(np.diff(log.t))) if len(log.t) > 1 else 0.5
    return np.asarray(log.voltage, float), q.reshape(len(log.t), -1), dt


def _as_sequences(X, y=None):
    """Logs or arrays -> (list of V (T, 12), list of Q (T, 9) or None, dt)."""
    if isinstance(X, Log) or (isinstance(X, (list, tuple)) and X and isinstance(X[0], Log)):
        logs = [X] if isinstance(X, Log) else list(X)
        arr = [log_arrays(lg) for lg in logs]
        return [a[0] for a in arr], [a[1] for a in arr], arr[0][2]
    Vs = [X] if isinstance(X, np.ndarray) else list(X)
    Vs = [np.asarray(v, float) for v in Vs]
    if not Vs:
        raise ValueError("no sequences given")
    for v in Vs:
        if v.ndim != 2 or v.shape[1] != N_IN or len(v) < 1:
            raise ValueError(f"voltages must be (T, {N_IN}) arrays, got shape {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ValueError("voltages contain NaN or inf")
    Qs = None
    if y is not None:
        Qs = [y] if isinstance(y, np.ndarray) else list(y)
        Qs = [np.asarray(q, float) for q in Qs]
        if len(Qs) != len(Vs) or any(q.shape != (len(v), N_OUT) for q, v in zip(Qs, Vs)):
            raise ValueError(f"targets must be one (T, {N_OUT}) array per voltage sequence")
        if not all(np.all(np.isfinite(q)) for q in Qs):
            raise ValueError("targets contain NaN or inf")
    return Vs, Qs, None


def rmse_mm(Q_true, Q_pred) -> float:
    """sqrt(mean over samples and the 9 parameters of the squared error), mm."""
    a = np.concatenate([np.asarray(q, float).reshape(-1, N_OUT) for q in
                        (Q_true if isinstance(Q_true, list) else [Q_true])])
    b = np.concatenate([np.asarray(q, float).reshape(-1, N_OUT) for q in
                        (Q_pred if isinstance(Q_pred, list) else [Q_pred])])
    return float(np.sqrt(np.mean((a - b) ** 2)))


class _MLP(nn.Module):
    def __init__(self, h1: int, h2: int):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(N_IN, h1), nn.Tanh(), nn.Linear(h1, h2), nn.Tanh(),
                                 nn.Linear(h2, N_OUT))

    def forward(self, x):
        return self.net(x)


class _LSTM(nn.Module):
    def __init__(self, hidden: int, dropout: float):
        super().__init__()
        self.lstm = nn.LSTM(N_IN, hidden, batch_first=True)
        self.drop = nn.Dropout(dropout)
        self.fc = nn.Linear(hidden, N_OUT)

    def forward(self, x):
        h, _ = self.lstm(x)
        return self.fc(self.drop(h))


class _Base(BaseEstimator):
    def _fit_common(self, X, y, val):
        Vs, Qs, dt = _as_sequences(X, y)
        if Qs is None:
            raise ValueError("fit on arrays needs targets y")
        source = {"logs": [str(lg.meta.get("source", "?")) for lg in
                           ([X] if isinstance(X, Log) else X)]} if dt is not None else {}
        if val is not None:
            Vv, Qv, _ = _as_sequences(val[0] if isinstance(val, tuple) else val,
                                      val[1] if isinstance(val, tuple) else None)
            if Qv is None:
                raise ValueError("validation data need targets")
        else:
            Vv = Qv = None
        if int(self.epochs) < 1 or not self.lr > 0:
            raise ValueError("epochs must be >= 1 and lr > 0")
        Vall, Qall = np.concatenate(Vs), np.concatenate(Qs)
        self.v_mean_, self.v_std_ = Vall.mean(0), Vall.std(0) + 1e-9
        self.q_mean_, self.q_std_ = Qall.mean(0), Qall.std(0) + 1e-9
        self.sample_period_ = float(dt if dt is not None else self.sample_period)
        zs = lambda V: (V - self.v_mean_) / self.v_std_  # noqa: E731
        zq = lambda Q: (Q - self.q_mean_) / self.q_std_  # noqa: E731
        with seeded(self.random_state) as rng:
            self._rebuild()
            Xtr, Ytr = self._train_arrays([zs(v) for v in Vs], [zq(q) for q in Qs])
            Xva = Yva = None
            if Vv is not None:
                Xva, Yva = self._train_arrays([zs(v) for v in Vv], [zq(q) for q in Qv],
                                              validation=True)
            hist = train_regressor(self.net_, Xtr, Ytr, Xva, Yva, epochs=int(self.epochs),
                                   batch_size=int(self.batch_size), lr=float(self.lr),
                                   weight_decay=float(self.weight_decay), rng=rng,
                                   verbose=self.verbose, desc=type(self).__name__)
        self.best_epoch_ = int(hist["best_epoch"])
        self.provenance_ = self._provenance(source, n_samples=len(Vall))
        return self

    def predict(self, X):
        """(T, 9) mm for a TrunkLog or a (T, 12) voltage array; a list for a list."""
        self._check_fitted()
        single = isinstance(X, (Log, np.ndarray))
        Vs, _, _ = _as_sequences(X)
        out = [self._predict_seq((v - self.v_mean_) / self.v_std_) * self.q_std_ + self.q_mean_
               for v in Vs]
        return out[0] if single else out


class Arch1(_Base):
    """MLP (two hidden layers h1, h2) + first-order low-pass filters (cutoff_hz) on the 9
    outputs; ``sample_period`` (s) is used for the filter when fitted on arrays."""

    def __init__(self, h1: int = 16, h2: int = 16, cutoff_hz: float = 0.5,
                 sample_period: float = 0.5, epochs: int = 300, lr: float = 3e-3,
                 batch_size: int = 64, weight_decay: float = 1e-4,
                 random_state: int | None = 0, verbose: bool = False):
        self.h1, self.h2, self.cutoff_hz = h1, h2, cutoff_hz
        self.sample_period = sample_period
        self.epochs, self.lr, self.batch_size = epochs, lr, batch_size
        self.weight_decay, self.random_state, self.verbose = weight_decay, random_state, verbose

    def fit(self, X, y=None, val=None):
        if int(self.h1) < 1 or int(self.h2) < 1 or not self.cutoff_hz > 0:
            raise ValueError("h1, h2 must be >= 1 and cutoff_hz > 0")
        return self._fit_common(X, y, val)

    def _rebuild(self):
        self.net_ = _MLP(int(self.h1), int(self.h2))

    def _train_arrays(self, Vs, Qs, validation=False):
        return np.concatenate(Vs), np.concatenate(Qs)

    def _predict_seq(self, Z):
        with torch.no_grad(), torch_threads(1):
            y = self.net_(torch.as_tensor(Z, dtype=torch.float32)).double().numpy()
        tau = 1.0 / (2 * np.pi * float(self.cutoff_hz))
        a = self.sample_period_ / (self.sample_period_ + tau)
        out = np.empty_like(y)
        out[0] = y[0]
        for k in range(1, len(y)):
            out[k] = out[k - 1] + a * (y[k] - out[k - 1])
        return out


class Arch2(_Base):
    """LSTM (hidden states) -> dropout -> fully connected, trained on chunks of ``chunk``
    consecutive samples (chunks start every chunk/2 samples; validation chunks are shortened
    to the shortest validation log when needed)."""

    def __init__(self, hidden: int = 100, dropout: float = 0.1, chunk: int = 40,
                 epochs: int = 150, lr: float = 3e-3, batch_size: int = 16,
                 weight_decay: float = 1e-4, sample_period: float = 0.5,
                 random_state: int | None = 0, verbose: bool = False):
        self.hidden, self.dropout, self.chunk = hidden, dropout, chunk
        self.epochs, self.lr, self.batch_size = epochs, lr, batch_size
        self.weight_decay, self.sample_period = weight_decay, sample_period
        self.random_state, self.verbose = random_state, verbose

    def fit(self, X, y=None, val=None):
        if int(self.hidden) < 1 or not 0.0 <= float(self.dropout) < 1.0 or int(self.chunk) < 2:
            raise ValueError("hidden >= 1, 0 <= dropout < 1 and chunk >= 2 are required")
        return self._fit_common(X, y, val)

    def _rebuild(self):
        self.net_ = _LSTM(int(self.hidden), float(self.dropout))

    def _train_arrays(self, Vs, Qs, validation=False):
        L = int(self.chunk)
        if validation:  # short validation logs: chunks as long as the shortest one allows
            L = max(2, min(L, min(len(v) for v in Vs)))
        X, Y = [], []
        for v, q in zip(Vs, Qs):
            if len(v) < L:
                continue
            for s in range(0, len(v) - L + 1, max(1, L // 2)):
                X.append(v[s:s + L])
                Y.append(q[s:s + L])
        if not X:
            raise ValueError(f"every sequence is shorter than chunk = {L} samples")
        return np.array(X), np.array(Y)

    def _predict_seq(self, Z):
        self.net_.eval()
        with torch.no_grad(), torch_threads(1):
            return self.net_(torch.as_tensor(Z[None], dtype=torch.float32))[0].double().numpy()


__all__ = ["Arch1", "Arch2", "log_arrays", "rmse_mm"]
