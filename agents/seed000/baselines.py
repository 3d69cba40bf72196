"""Baselines of seed 000 Table III/IV: Gaussian process [25], FNN [12] and the constant-curvature
model with a geometric pressure mapping [2].

All three are IK estimators with the same log/array interface as ``SequenceIK`` (default input
X, m = 0: static maps without hysteresis memory).

- ``GaussianProcess``: exact GP regression per output with an RBF kernel (ARD length scales,
  signal and noise variances) whose hyperparameters maximise the log marginal likelihood
  (L-BFGS-B with analytic gradients, restarts from random_state); numpy/scipy only.
- ``FNN``: a feed-forward net (2 x 64 tanh) trained with Adam on the same split.
- ``GeometricIK``: CC inversion (tip displacement -> bending angle theta, plane phi) and a
  static linear pressure-moment map theta = k |M|, phi = angle(M) + alpha, M = sum_j p_j d_j
  (bar, d_j the chamber directions at 0/120/240 deg). k (rad/bar) and alpha (rad) are fitted by
  least squares on the settled training samples; the inverse realises M with the two chambers
  that bracket its direction (non-negative pressures).
"""

from __future__ import annotations

import numpy as np
import torch
from scipy.linalg import cho_factor, cho_solve
from scipy.optimize import least_squares, minimize

from ..common.estimator import WindowRegressor
from ..common.training import torch_threads, train_regressor
from .cc import bend_angle, bend_radius
from .ik import IKMixin
from .nets import MLPNet

CHAMBER_ANGLES = np.array([0.0, 2 * np.pi / 3, 4 * np.pi / 3])


# ------------------------------------------------------------------------------ GP
def _sqdist(A, B, ell):
    a, b = A / ell, B / ell
    return np.maximum((a * a).sum(1)[:, None] + (b * b).sum(1)[None, :] - 2 * a @ b.T, 0.0)


def gp_nll(log_params: np.ndarray, X: np.ndarray, y: np.ndarray, ard: bool):
    """Negative log marginal likelihood and its gradient for one output.

    log_params = (log ell_1..d (or one), log sigma_f, log sigma_n); X (n, d), y (n,)."""
    n, d = X.shape
    nl = d if ard else 1
    ell = np.exp(log_params[:nl])
    sf2, sn2 = np.exp(2 * log_params[nl]), np.exp(2 * log_params[nl + 1])
    Kf = sf2 * np.exp(-0.5 * _sqdist(X, X, ell))
    K = Kf + (sn2 + 1e-8) * np.eye(n)
    try:
        c = cho_factor(K, lower=True)
    except np.linalg.LinAlgError:
        return 1e10, np.zeros_like(log_params)
    alpha = cho_solve(c, y)
    nll = 0.5 * y @ alpha + np.log(np.diag(c[0])).sum() + 0.5 * n * np.log(2 * np.pi)
    A = np.outer(alpha, alpha) - cho_solve(c, np.eye(n))  # dNLL/dK = -A/2
    g = np.empty_like(log_params)
    if ard:
        for j in range(d):
            D = (X[:, j, None] - X[None, :, j]) ** 2 / ell[j] ** 2
            g[j] = -0.5 * np.sum(A * Kf * D)
    else:
        D = _sqdist(X, X, ell)
        g[0] = -0.5 * np.sum(A * Kf * D)
    g[nl] = -0.5 * np.sum(A * 2 * Kf)
    g[nl + 1] = -0.5 * np.trace(A) * 2 * sn2
    return float(nll), g


class GaussianProcess(IKMixin, WindowRegressor):
    """Exact GP regression (RBF kernel, marginal-likelihood hyperparameters), one GP per output
    on standardised inputs/targets. ``n_restarts`` extra random starts (log-uniform around the
    data scale) besides the deterministic one; ``ard``: one length scale per input feature."""

    def __init__(self, input: str = "X", m: int = 0, ard: bool = True, n_restarts: int = 2,
                 max_iter: int = 200, val_fraction: float = 0.1, traj_len: int = 50,
                 role: str | None = None, chambers=None, p_max: float = 1.8,
                 random_state: int | None = 0, verbose: bool = False):
        self.input = input
        self.m = m
        self.ard = ard
        self.n_restarts = n_restarts
        self.max_iter = max_iter
        self.val_fraction = val_fraction
        self.traj_len = traj_len
        self.role = role
        self.chambers = chambers
        self.p_max = p_max
        self.random_state = random_state
        self.verbose = verbose

    def _fit_core(self, Wtr, Ytr, Wva, Yva, rng) -> None:
        X = Wtr.reshape(len(Wtr), -1)
        d = X.shape[1]
        nl = d if self.ard else 1
        params, alphas = [], []
        for j in range(Ytr.shape[1]):
            y = Ytr[:, j]
            starts = [np.r_[np.zeros(nl), 0.0, np.log(0.1)]]
            for _ in range(self.n_restarts):
                starts.append(np.r_[rng.uniform(-1.5, 1.5, nl), rng.uniform(-0.5, 0.5),
                                    rng.uniform(np.log(1e-3), np.log(0.5))])
            best = None
            for s in starts:
                res = minimize(gp_nll, s, args=(X, y, self.ard), jac=True, method="L-BFGS-B",
                               bounds=[(-5, 5)] * nl + [(-4, 4), (np.log(1e-4), np.log(2.0))],
                               options={"maxiter": self.max_iter})
                if best is None or res.fun < best.fun:
                    best = res
            p = best.x
            ell = np.exp(p[:nl])
            sf2, sn2 = np.exp(2 * p[nl]), np.exp(2 * p[nl + 1])
            K = sf2 * np.exp(-0.5 * _sqdist(X, X, ell)) + (sn2 + 1e-8) * np.eye(len(X))
            alphas.append(cho_solve(cho_factor(K, lower=True), y))
            params.append(p)
        self.log_params_ = np.array(params)
        self.alpha_ = np.array(alphas).T  # (n, o)
        self.X_train_ = X.copy()

    def _predict_core(self, W) -> np.ndarray:
        X = W.reshape(len(W), -1)
        d = X.shape[1]
        nl = d if self.ard else 1
        out = np.empty((len(X), self.alpha_.shape[1]))
        for j, p in enumerate(self.log_params_):
            ell, sf2 = np.exp(p[:nl]), np.exp(2 * p[nl])
            out[:, j] = (sf2 * np.exp(-0.5 * _sqdist(X, self.X_train_, ell))) @ self.alpha_[:, j]
        return out


# ----------------------------------------------------------------------------- FNN
class FNN(IKMixin, WindowRegressor):
    """Feed-forward IK on the flattened window: ``hidden`` layer widths, ``activation``
    "tanh" | "relu", Adam (``lr``, ``weight_decay``, ``batch_size``, ``epochs``)."""

    def __init__(self, input: str = "X", m: int = 0, hidden=(64, 64), activation: str = "tanh",
                 lr: float = 1e-3, weight_decay: float = 1e-5, batch_size: int = 32,
                 epochs: int = 500, val_fraction: float = 0.1, traj_len: int = 50,
                 role: str | None = None, chambers=None, p_max: float = 1.8,
                 random_state: int | None = 0, verbose: bool = True):
        self.input = input
        self.m = m
        self.hidden = hidden
        self.activation = activation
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

    def _rebuild(self) -> None:
        self.net_ = MLPNet(self.n_features_in_ * self.window_, self.n_outputs_,
                           tuple(self.hidden), self.activation)

    def _fit_core(self, Wtr, Ytr, Wva, Yva, rng) -> None:
        self._rebuild()
        self.history_ = train_regressor(self.net_, Wtr, Ytr, Wva, Yva, epochs=self.epochs,
                                        batch_size=self.batch_size, lr=self.lr,
                                        weight_decay=self.weight_decay, rng=rng,
                                        verbose=self.verbose, desc="FNN")

    def _predict_core(self, W) -> np.ndarray:
        self.net_.eval()
        with torch.no_grad(), torch_threads(1):
            return self.net_(torch.as_tensor(W, dtype=torch.float32)).double().numpy()


# ----------------------------------------------------------------------- geometric
def chamber_directions(angle0: float = 0.0) -> np.ndarray:
    """(3, 2) unit vectors toward the chambers (angle0 + 0/120/240 deg)."""
    a = angle0 + CHAMBER_ANGLES
    return np.stack([np.cos(a), np.sin(a)], axis=1)


def allocate_moment(M: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """Non-negative pressures (..., 3) bar with sum_j p_j d_j = M (..., 2): the two chambers
    whose directions bracket M carry it (the least-pressure non-negative solution)."""
    M = np.asarray(M, float)
    flat = M.reshape(-1, 2)
    out = np.zeros((len(flat), 3))
    for i, v in enumerate(flat):
        best = None
        for a, b in ((0, 1), (1, 2), (2, 0)):
            coef = np.linalg.solve(np.stack([dirs[a], dirs[b]], axis=1), v)
            if np.all(coef >= -1e-12):
                best = (a, b, np.maximum(coef, 0.0))
                break
        a, b, coef = best
        out[i, a], out[i, b] = coef
    return out.reshape(M.shape[:-1] + (3,))


class GeometricIK(IKMixin, WindowRegressor):
    """CC + geometric pressure mapping [2] for one segment (static, no hysteresis memory).

    ``length`` (mm): the segment's soft length for the CC inversion; ``chamber_angle0`` (rad):
    direction of chamber 1. Learned: ``gain_`` k (rad per bar of moment |M|) and ``alpha_``
    (rad, the bending plane relative to M's direction) by least squares on the settled
    training samples (input X, m = 0 only)."""

    def __init__(self, length: float = 22.0, chamber_angle0: float = 0.0, input: str = "X",
                 m: int = 0, val_fraction: float = 0.1, traj_len: int = 50,
                 role: str | None = None, chambers=None, p_max: float = 1.8,
                 random_state: int | None = 0, verbose: bool = False):
        self.length = length
        self.chamber_angle0 = chamber_angle0
        self.input = input
        self.m = m
        self.val_fraction = val_fraction
        self.traj_len = traj_len
        self.role = role
        self.chambers = chambers
        self.p_max = p_max
        self.random_state = random_state
        self.verbose = verbose

    def fit(self, X, y=None, groups=None):
        if self.input != "X" or self.m != 0:
            raise ValueError("GeometricIK is static: input must be 'X' and m 0")
        return super().fit(X, y, groups)

    def forward(self, q: np.ndarray) -> np.ndarray:
        """Tip displacement (..., 2) mm for pressures (..., 3) bar under the fitted map."""
        M = np.asarray(q, float) @ chamber_directions(self.chamber_angle0)
        mag = np.linalg.norm(M, axis=-1)
        r = bend_radius(self.gain_ * mag, self.length)
        ang = np.arctan2(M[..., 1], M[..., 0]) + self.alpha_
        return np.stack([r * np.cos(ang), r * np.sin(ang)], axis=-1)

    def inverse(self, xy: np.ndarray) -> np.ndarray:
        """Pressures (..., 3) bar for tip displacements (..., 2) mm (unclipped)."""
        xy = np.asarray(xy, float)
        th = bend_angle(np.linalg.norm(xy, axis=-1), self.length)
        ang = np.arctan2(xy[..., 1], xy[..., 0]) - self.alpha_
        mag = th / self.gain_
        M = np.stack([mag * np.cos(ang), mag * np.sin(ang)], axis=-1)
        return allocate_moment(M, chamber_directions(self.chamber_angle0))

    def _fit_core(self, Wtr, Ytr, Wva, Yva, rng) -> None:
        # back to physical units: the map is fitted on positions and pressures themselves
        X = Wtr[:, -1] * self.x_std_ + self.x_mean_
        Q = Ytr * self.y_std_ + self.y_mean_
        if Q.shape[1] != 3:
            raise ValueError(f"GeometricIK drives one segment (3 chambers), got {Q.shape[1]}")
        xy = X[:, :2]
        Md = Q @ chamber_directions(self.chamber_angle0)
        mag = np.linalg.norm(Md, axis=1)
        scale = np.median(bend_angle(np.linalg.norm(xy, axis=1), self.length)[mag > 0.2]
                          / mag[mag > 0.2]) if np.any(mag > 0.2) else 0.1

        def resid(p):
            self.gain_, self.alpha_ = float(np.exp(p[0])), float(p[1])
            return (self.forward(Q) - xy).ravel()

        best = None
        for a0 in np.linspace(-np.pi, np.pi, 12, endpoint=False):
            res = least_squares(resid, [np.log(scale), a0])
            if best is None or res.cost < best.cost:
                best = res
        self.gain_, self.alpha_ = float(np.exp(best.x[0])), float(np.angle(np.exp(1j * best.x[1])))

    def _predict_core(self, W) -> np.ndarray:
        X = W[:, -1] * self.x_std_ + self.x_mean_
        return (self.inverse(X[:, :2]) - self.y_mean_) / self.y_std_


__all__ = ["GaussianProcess", "FNN", "GeometricIK", "gp_nll", "allocate_moment",
           "chamber_directions"]
