"""Regressors on windows of m+1 feature vectors: the shared fit/predict/split/scale machinery.

``fit`` accepts either logs (a ``softenvs.logs.Log`` or a list of them, turned into windows by the
subclass's ``_dataset``) or arrays: windows ``W (n, m+1, d)`` (a 2-D ``(n, d)`` array is a
window of one step) with targets ``y (n, o)`` and optional trajectory ids ``groups (n,)`` for the
split (default: consecutive chunks of ``traj_len`` windows). The split is trajectory-wise
(``val_fraction`` of the trajectories, at least one, go to validation), inputs and targets are
standardised with training-set statistics, then the subclass's ``_fit_core`` runs inside
``seeded(random_state)``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from softenvs.logs import Log

from .base import BaseEstimator, seeded
from .data import split_groups


def _is_logs(X) -> bool:
    return isinstance(X, Log) or (isinstance(X, (list, tuple)) and len(X) > 0
                                  and all(isinstance(x, Log) for x in X))


class WindowRegressor(BaseEstimator, ABC):
    """Base of every windowed model. Subclasses store at least ``m``, ``val_fraction``,
    ``traj_len``, ``random_state`` and ``verbose`` and implement ``_fit_core``/``_predict_core``
    (standardised arrays) and, to accept logs, ``_dataset``."""

    def _dataset(self, logs):
        raise TypeError(f"{type(self).__name__} cannot be fitted on logs; pass arrays")

    @abstractmethod
    def _fit_core(self, Wtr, Ytr, Wva, Yva, rng) -> None:
        """Learn from standardised windows Wtr (n, m+1, d) and targets Ytr (n, o); the
        validation arrays are None when there is no validation set."""

    @abstractmethod
    def _predict_core(self, W) -> np.ndarray:
        """Standardised targets (n, o) for standardised windows (n, m+1, d)."""

    @staticmethod
    def _as_windows(X) -> np.ndarray:
        W = np.asarray(X, float)
        if W.ndim == 2:
            W = W[:, None, :]
        if W.ndim != 3:
            raise ValueError(f"windows must be (n, m+1, d) or (n, d), got shape {W.shape}")
        return W

    def fit(self, X, y=None, groups=None):
        """Fit on logs or on windows ``X`` with targets ``y``; returns self."""
        if _is_logs(X):
            W, Y, G, source = self._dataset([X] if isinstance(X, Log) else list(X))
        else:
            if y is None:
                raise ValueError("fit(arrays) needs targets y")
            W = self._as_windows(X)
            Y = np.asarray(y, float)
            Y = Y[:, None] if Y.ndim == 1 else Y
            G = (np.arange(len(W)) // max(1, int(self.traj_len)) if groups is None
                 else np.asarray(groups))
            source = {"arrays": True}
        if len(W) != len(Y) or len(W) != len(G):
            raise ValueError(f"{len(W)} windows, {len(Y)} targets, {len(G)} groups")
        if W.shape[1] != self.m + 1:
            raise ValueError(f"windows have {W.shape[1]} steps; m={self.m} needs {self.m + 1}")
        if len(W) < 2:
            raise ValueError(f"need at least 2 training windows, got {len(W)}")
        with seeded(self.random_state) as rng:
            tr, va = split_groups(G, self.val_fraction, rng)
            flat = W[tr].reshape(-1, W.shape[-1])
            self.x_mean_ = flat.mean(axis=0)
            self.x_std_ = np.where(flat.std(axis=0) > 1e-9, flat.std(axis=0), 1.0)
            self.y_mean_ = Y[tr].mean(axis=0)
            self.y_std_ = np.where(Y[tr].std(axis=0) > 1e-9, Y[tr].std(axis=0), 1.0)
            self.n_features_in_ = int(W.shape[-1])
            self.n_outputs_ = int(Y.shape[-1])
            self.window_ = int(W.shape[1])
            Ws, Ys = self._scale_x(W), (Y - self.y_mean_) / self.y_std_
            self._fit_core(Ws[tr], Ys[tr], Ws[va] if va.any() else None,
                           Ys[va] if va.any() else None, rng)
        self.n_train_ = int(tr.sum())
        self.n_val_ = int(va.sum())
        self.val_groups_ = np.unique(G[va]) if va.any() else np.zeros(0, int)
        self.val_rmse_ = (float(np.sqrt(np.mean((self.predict(W[va]) - Y[va]) ** 2)))
                          if va.any() else float("nan"))
        self.provenance_ = self._provenance(source, len(W))
        return self

    def _scale_x(self, W):
        return (W - self.x_mean_) / self.x_std_

    def predict(self, X) -> np.ndarray:
        """Targets (n, o) for windows (n, m+1, d) (or (n, d) when m = 0), in training units."""
        self._check_fitted()
        W = self._as_windows(X)
        if W.shape[1:] != (self.window_, self.n_features_in_):
            raise ValueError(f"expected windows of shape (n, {self.window_}, "
                             f"{self.n_features_in_}), got {W.shape}")
        if len(W) == 0:
            return np.zeros((0, self.n_outputs_))
        return self._predict_core(self._scale_x(W)) * self.y_std_ + self.y_mean_


__all__ = ["WindowRegressor"]
