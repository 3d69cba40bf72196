"""Learned kinematics of the scissor DTPM (seed 002): ``LearnedKinematics``.

direction "inverse": inputs (X mm, Y mm[, M g]) -> outputs (theta1, theta2) deg;
direction "forward": inputs (theta1 deg, theta2 deg[, M g]) -> outputs (X, Y) mm.
Positions are the platform midpoint in frame {B} (origin A1, X along A1A2, Y up); the angles are
the commanded ones, eq. (8) of the PWM commands; M is the gravity sensor's load reading.
``use_load=False`` drops the load feature (the model of the paper's dataset study, Sec. III-C).

``fit(log)`` takes a ``ScissorLog`` (softenvs.robots.scissor_dtpm.logfile) or a list of them, or
arrays ``fit(X (n, d), y (n, 2))`` with d = 3 (2 without the load) in the units above. Inputs and
targets are standardised with the training statistics; Adam on the MSE (paper: lr 0.01), all
epochs, no validation split (the paper's 100-sample training set has none).
"""

from __future__ import annotations

import numpy as np
import torch

from softenvs.logs import Log

from ..common.base import BaseEstimator, seeded
from ..common.training import torch_threads, train_regressor
from .nets import MLPNet, RecurrentConvNet

ARCHS = ("gru", "lstm", "mlp")
DIRECTIONS = ("inverse", "forward")


def log_arrays(log) -> dict[str, np.ndarray]:
    """{"theta_deg" (n, 2), "xy_mm" (n, 2), "load_g" (n,)} of a ScissorLog (or a list)."""
    logs = [log] if isinstance(log, Log) else list(log)
    if not logs or not all(isinstance(x, Log) for x in logs):
        raise ValueError("expected a ScissorLog or a non-empty list of them")
    th, xy, m = [], [], []
    for lg in logs:
        if "platform" not in lg.pos or "load_g" not in getattr(lg, "channels", {}):
            raise ValueError("log lacks pos['platform'] or channels['load_g'] (not a ScissorLog)")
        th.append((1750.0 - np.asarray(lg.u, float)) / 10.0)  # eq. (8), degrees
        xy.append(np.asarray(lg.pos["platform"], float)[:, :2])
        m.append(np.asarray(lg.channels["load_g"], float))
    return {"theta_deg": np.concatenate(th), "xy_mm": np.concatenate(xy),
            "load_g": np.concatenate(m)}


class LearnedKinematics(BaseEstimator):
    """GRU + Conv1D (``arch="gru"``, the paper's model), LSTM + Conv1D or MLP 128-64-32-8
    kinematics, forward or inverse, with or without the load feature."""

    def __init__(self, arch: str = "gru", direction: str = "inverse", use_load: bool = True,
                 hidden: int = 40, kernel_size: int = 3, mlp_hidden=(128, 64, 32, 8),
                 epochs: int = 600, lr: float = 0.01, batch_size: int = 32,
                 weight_decay: float = 0.0, random_state: int | None = 0,
                 verbose: bool = False):
        self.arch = arch
        self.direction = direction
        self.use_load = use_load
        self.hidden = hidden
        self.kernel_size = kernel_size
        self.mlp_hidden = mlp_hidden
        self.epochs = epochs
        self.lr = lr
        self.batch_size = batch_size
        self.weight_decay = weight_decay
        self.random_state = random_state
        self.verbose = verbose

    # ------------------------------------------------------------------ data
    @property
    def n_inputs(self) -> int:
        return 3 if self.use_load else 2

    def arrays_from_log(self, log) -> tuple[np.ndarray, np.ndarray]:
        """(X, y) of this model's direction from ScissorLog(s)."""
        a = log_arrays(log)
        if self.direction == "inverse":
            X, y = a["xy_mm"], a["theta_deg"]
        else:
            X, y = a["theta_deg"], a["xy_mm"]
        if self.use_load:
            X = np.column_stack([X, a["load_g"]])
        return X, y

    def _check_X(self, X) -> np.ndarray:
        X = np.asarray(X, float)
        if X.ndim == 1 and X.shape[0] == self.n_inputs:
            X = X[None]
        if X.ndim != 2 or X.shape[1] != self.n_inputs:
            raise ValueError(f"inputs must be (n, {self.n_inputs}) "
                             f"({'with' if self.use_load else 'without'} the load), "
                             f"got shape {X.shape}")
        if not np.all(np.isfinite(X)):
            raise ValueError("inputs contain NaN or inf")
        return X

    def _check_params(self) -> None:
        if self.arch not in ARCHS:
            raise ValueError(f"arch must be one of {ARCHS}, got {self.arch!r}")
        if self.direction not in DIRECTIONS:
            raise ValueError(f"direction must be one of {DIRECTIONS}, got {self.direction!r}")
        if int(self.epochs) < 1 or int(self.batch_size) < 1 or not self.lr > 0:
            raise ValueError("epochs and batch_size must be >= 1 and lr > 0")

    # ------------------------------------------------------------------- fit
    def _rebuild(self) -> None:
        if self.arch == "mlp":
            self.net_ = MLPNet(self.n_inputs, 2, tuple(self.mlp_hidden))
        else:
            self.net_ = RecurrentConvNet(self.n_inputs, 2, int(self.hidden),
                                         int(self.kernel_size), cell=self.arch)

    def fit(self, X, y=None):
        """Fit on ScissorLog(s) or on arrays X (n, d), y (n, 2); returns self."""
        self._check_params()
        source = {}
        if isinstance(X, Log) or (isinstance(X, (list, tuple)) and X
                                  and all(isinstance(x, Log) for x in X)):
            logs = [X] if isinstance(X, Log) else list(X)
            source = {"logs": [str(lg.meta.get("source", "?")) for lg in logs]}
            X, y = self.arrays_from_log(logs)
        elif y is None:
            raise ValueError("fit on arrays needs targets y (n, 2)")
        X = self._check_X(X)
        y = np.asarray(y, float)
        if y.ndim != 2 or y.shape != (len(X), 2) or not np.all(np.isfinite(y)):
            raise ValueError(f"targets must be finite (n, 2) = ({len(X)}, 2), got {y.shape}")
        if len(X) < 2:
            raise ValueError("need at least two samples")
        self.x_mean_, self.x_std_ = X.mean(0), X.std(0) + 1e-9
        self.y_mean_, self.y_std_ = y.mean(0), y.std(0) + 1e-9
        if self.use_load and X[:, -1].std() < 1e-6:
            self.x_std_[-1] = 1.0  # one load only: the feature is a constant offset
        with seeded(self.random_state) as rng:
            self._rebuild()
            hist = train_regressor(self.net_, (X - self.x_mean_) / self.x_std_,
                                   (y - self.y_mean_) / self.y_std_, None, None,
                                   epochs=int(self.epochs), batch_size=int(self.batch_size),
                                   lr=float(self.lr), weight_decay=float(self.weight_decay),
                                   rng=rng, verbose=self.verbose,
                                   desc=f"{self.arch} {self.direction}")
        self.train_loss_ = np.asarray(hist["train"], float)
        self.provenance_ = self._provenance(source, n_samples=len(X))
        return self

    # --------------------------------------------------------------- predict
    def predict(self, X) -> np.ndarray:
        """Outputs (n, 2): angles deg (inverse) or positions mm (forward)."""
        self._check_fitted()
        X = self._check_X(X)
        self.net_.eval()
        with torch.no_grad(), torch_threads(1):
            z = self.net_(torch.as_tensor((X - self.x_mean_) / self.x_std_,
                                          dtype=torch.float32)).double().numpy()
        return z * self.y_std_ + self.y_mean_

    def predict_pwm(self, xy_mm, load_g=None) -> np.ndarray:
        """Inverse model only: servo commands (n, 2) us for targets (n, 2) mm under the load
        reading ``load_g`` (scalar or (n,), g; required when the model uses the load)."""
        if self.direction != "inverse":
            raise ValueError("predict_pwm needs an inverse model")
        xy = np.asarray(xy_mm, float).reshape(-1, 2)
        if self.use_load:
            if load_g is None:
                raise ValueError("this model takes the load as a feature: pass load_g (g)")
            X = np.column_stack([xy, np.broadcast_to(np.asarray(load_g, float), len(xy))])
        else:
            X = xy
        return 1750.0 - 10.0 * self.predict(X)


__all__ = ["LearnedKinematics", "log_arrays", "ARCHS", "DIRECTIONS"]
