"""Seed 001's two feedforward networks (Section 3.4): 3 inputs -> 25 hidden -> 3 linear outputs.

- ``ReferenceGenerator``: tip position x_ref (mm, base frame) -> bladder inflation times t_ref
  (ms), sigmoid hidden layer.
- ``StateEstimator``: the three cord voltages u_mes (V) -> the inflation times t_est (ms) the
  bladders currently hold, ReLU hidden layer ("all inputs and outputs should be positive").

Training follows the seed: 80 % train, 10 % validation, 10 % test (random split), at most 1000
epochs, stop after 6 consecutive validation checks without improvement (MATLAB's
"max_fail = 6"), keep the best validation epoch. The seed trains in MATLAB (whose default for
such a net is Levenberg-Marquardt, a second-order full-batch method); here one epoch is one
full-batch L-BFGS step (``lbfgs_iter`` inner iterations, strong-Wolfe line search), the
closest deterministic second-order analogue in torch. Inputs and targets are standardised
with training-set statistics.

Data: ``fit(log)`` takes a ``PaulLog`` (softenvs.robots.paul_segment.logfile) and uses its
inflation rows (the rows that follow a full deflation, u >= 0): the command is the inflation
time from empty, the row's tip/voltages are what it produced. ``fit(X, y)`` takes arrays.
"""

from __future__ import annotations

import copy

import numpy as np
import torch

from ..common.base import BaseEstimator, seeded
from ..common.training import progress_bar, torch_threads

T_MAX_MS = 1000.0


def _mlp(n_in: int, n_hidden: int, n_out: int, activation: str) -> torch.nn.Module:
    act = {"sigmoid": torch.nn.Sigmoid, "relu": torch.nn.ReLU, "tanh": torch.nn.Tanh}
    return torch.nn.Sequential(torch.nn.Linear(n_in, n_hidden), act[activation](),
                               torch.nn.Linear(n_hidden, n_out))


def inflation_rows(log) -> np.ndarray:
    """Indices of the protocol's inflation rows: a row with u >= 0 whose previous row is a full
    deflation (all valves exhausting for the full time)."""
    u = np.asarray(log.u, float)
    if u.ndim != 2 or u.shape[1] != 3:
        raise ValueError(f"log commands must be (N, 3) valve times (ms), got {u.shape}")
    defl = np.all(u <= -T_MAX_MS + 1e-9, axis=1)
    idx = np.nonzero(np.all(u >= 0, axis=1) & np.r_[False, defl[:-1]])[0]
    if len(idx) < 10:
        raise ValueError(f"log has {len(idx)} deflation+inflation protocol points; need >= 10 "
                         "(seed 001 protocol, softenvs.robots.paul_segment.synth)")
    return idx


class InflationFFNN(BaseEstimator):
    """A 3 -> n_hidden -> 3 regressor trained as in seed 001 (module docstring).

    Parameters: n_hidden (25), activation ("sigmoid" | "relu" | "tanh"), max_epochs (1000),
    max_fail (6 validation checks without improvement), lbfgs_iter (inner L-BFGS iterations per
    epoch), lr (L-BFGS step scale), split (train, val, test) fractions, random_state, verbose.
    Learned: net_, x_mean_/x_std_, y_mean_/y_std_, history_ (train/val/test MSE per epoch in
    standardised units, best_epoch), test_rmse_ (per-output RMSE on the test split, output
    units), provenance_.
    """

    input_name = "x"
    output_name = "t_ms"

    def __init__(self, *, n_hidden: int = 25, activation: str = "sigmoid",
                 max_epochs: int = 1000, max_fail: int = 6, lbfgs_iter: int = 20,
                 lr: float = 1.0, split: tuple = (0.8, 0.1, 0.1), random_state: int = 0,
                 verbose: bool = False):
        self.n_hidden = n_hidden
        self.activation = activation
        self.max_epochs = max_epochs
        self.max_fail = max_fail
        self.lbfgs_iter = lbfgs_iter
        self.lr = lr
        self.split = split
        self.random_state = random_state
        self.verbose = verbose

    # ------------------------------------------------------------------ data
    def _xy_from_log(self, log):
        """Inputs and targets from a PAUL log; the generic network only takes arrays."""
        raise ValueError(f"{type(self).__name__} is fitted on arrays (X, y); to fit on a log use "
                         "ReferenceGenerator or StateEstimator")

    def _check_params(self):
        if self.activation not in ("sigmoid", "relu", "tanh"):
            raise ValueError(f"activation must be sigmoid, relu or tanh, got {self.activation!r}")
        if int(self.n_hidden) != self.n_hidden or self.n_hidden < 1:
            raise ValueError(f"n_hidden must be a positive integer, got {self.n_hidden!r}")
        if self.max_epochs < 1 or self.max_fail < 1 or self.lbfgs_iter < 1:
            raise ValueError("max_epochs, max_fail and lbfgs_iter must be >= 1")
        s = np.asarray(self.split, float)
        if s.shape != (3,) or np.any(s < 0) or s[0] <= 0 or s[1] <= 0 or abs(s.sum() - 1) > 1e-6:
            raise ValueError(f"split must be (train, val, test) fractions summing to 1 with "
                             f"train, val > 0, got {self.split!r}")

    @staticmethod
    def _check_xy(X, y=None):
        X = np.asarray(X, float)
        if X.ndim != 2 or X.shape[1] != 3:
            raise ValueError(f"inputs must be (n, 3), got shape {X.shape}")
        if not np.all(np.isfinite(X)):
            raise ValueError("inputs contain NaN or inf")
        if y is None:
            return X
        y = np.asarray(y, float)
        if y.shape != X.shape:
            raise ValueError(f"targets must be (n, 3) like the inputs {X.shape}, got {y.shape}")
        if not np.all(np.isfinite(y)):
            raise ValueError("targets contain NaN or inf")
        if len(X) < 10:
            raise ValueError(f"need at least 10 samples, got {len(X)}")
        return X, y

    # ------------------------------------------------------------------- fit
    def fit(self, X, y=None):
        """Fit on a PaulLog (``y`` None) or on arrays X (n, 3), y (n, 3); returns self."""
        self._check_params()
        if y is None:
            if not hasattr(X, "u"):
                raise ValueError("fit needs a PaulLog or arrays X (n, 3) and y (n, 3)")
            source = {"log": X.meta.get("source", "log"), "env": X.meta.get("env")}
            X, y = self._xy_from_log(X)
        else:
            source = {"arrays": True}
        X, y = self._check_xy(X, y)
        n = len(X)
        with seeded(self.random_state) as rng:
            perm = rng.permutation(n)
            n_tr = max(1, int(round(self.split[0] * n)))
            n_va = max(1, int(round(self.split[1] * n)))
            tr, va, te = perm[:n_tr], perm[n_tr:n_tr + n_va], perm[n_tr + n_va:]
            self.x_mean_, self.x_std_ = X[tr].mean(0), X[tr].std(0) + 1e-9
            self.y_mean_, self.y_std_ = y[tr].mean(0), y[tr].std(0) + 1e-9
            Xs = torch.as_tensor((X - self.x_mean_) / self.x_std_, dtype=torch.float32)
            Ys = torch.as_tensor((y - self.y_mean_) / self.y_std_, dtype=torch.float32)
            self.net_ = _mlp(3, int(self.n_hidden), 3, self.activation)
            self.history_ = self._train(Xs, Ys, tr, va, te)
        pred = self.predict(X[te]) if len(te) else None
        self.test_rmse_ = (np.sqrt(np.mean((pred - y[te]) ** 2, axis=0)) if pred is not None
                           else np.full(3, np.nan))
        self.split_index_ = {"train": np.sort(tr), "val": np.sort(va), "test": np.sort(te)}
        self.provenance_ = self._provenance(source, n)
        return self

    def _train(self, Xs, Ys, tr, va, te) -> dict:
        net = self.net_
        loss_fn = torch.nn.MSELoss()
        opt = torch.optim.LBFGS(net.parameters(), lr=self.lr, max_iter=int(self.lbfgs_iter),
                                history_size=20, line_search_fn="strong_wolfe")
        xt, yt = Xs[tr], Ys[tr]
        hist = {"train": [], "val": [], "test": [], "best_epoch": 0}
        best, best_state, fails = np.inf, copy.deepcopy(net.state_dict()), 0

        def closure():
            opt.zero_grad(set_to_none=True)
            loss = loss_fn(net(xt), yt)
            loss.backward()
            return loss

        with progress_bar(bool(self.verbose)) as bar, torch_threads(1):
            task = bar.add_task(type(self).__name__, total=int(self.max_epochs), info="")
            for ep in range(int(self.max_epochs)):
                net.train()
                opt.step(closure)
                net.eval()
                with torch.no_grad():
                    ltr = float(loss_fn(net(xt), yt))
                    lva = float(loss_fn(net(Xs[va]), Ys[va]))
                    lte = float(loss_fn(net(Xs[te]), Ys[te])) if len(te) else float("nan")
                hist["train"].append(ltr)
                hist["val"].append(lva)
                hist["test"].append(lte)
                if lva < best - 1e-12:
                    best, best_state, fails = lva, copy.deepcopy(net.state_dict()), 0
                    hist["best_epoch"] = ep
                else:
                    fails += 1
                bar.update(task, advance=1, info=f"train {ltr:.4f} val {lva:.4f}")
                if fails >= self.max_fail:
                    break
        net.load_state_dict(best_state)
        net.eval()
        hist["epochs_run"] = len(hist["train"])
        return hist

    def _rebuild(self) -> None:
        self.net_ = _mlp(3, int(self.n_hidden), 3, self.activation)

    # --------------------------------------------------------------- predict
    def predict(self, X) -> np.ndarray:
        """Outputs (n, 3) for inputs (n, 3) (a single (3,) input gives (3,))."""
        self._check_fitted()
        X = np.asarray(X, float)
        single = X.ndim == 1
        X = self._check_xy(X[None] if single else X)
        with torch.no_grad(), torch_threads(1):
            z = self.net_(torch.as_tensor((X - self.x_mean_) / self.x_std_, dtype=torch.float32))
        out = z.numpy().astype(float) * self.y_std_ + self.y_mean_
        return out[0] if single else out


class ReferenceGenerator(InflationFFNN):
    """Tip position (mm) -> inflation times (ms): seed 001's Reference Generator (sigmoid).

    ``predict`` returns the network output; ``times(x)`` clips it to the valve range
    [0, 1000] ms, the times that are sent."""

    input_name = "tip_mm"

    def __init__(self, *, n_hidden: int = 25, activation: str = "sigmoid",
                 max_epochs: int = 1000, max_fail: int = 6, lbfgs_iter: int = 20,
                 lr: float = 1.0, split: tuple = (0.8, 0.1, 0.1), random_state: int = 0,
                 verbose: bool = False):
        super().__init__(n_hidden=n_hidden, activation=activation, max_epochs=max_epochs,
                         max_fail=max_fail, lbfgs_iter=lbfgs_iter, lr=lr, split=split,
                         random_state=random_state, verbose=verbose)

    def _xy_from_log(self, log):
        if "tip" not in getattr(log, "pos", {}):
            raise ValueError("log has no 'tip' positions (a PaulLog is needed)")
        idx = inflation_rows(log)
        return np.asarray(log.pos["tip"], float)[idx], np.asarray(log.u, float)[idx]

    def times(self, x_mm) -> np.ndarray:
        return np.clip(self.predict(x_mm), 0.0, T_MAX_MS)


class StateEstimator(InflationFFNN):
    """Cord voltages (V) -> inflation times held (ms): seed 001's State Estimator (ReLU)."""

    input_name = "volts"

    def __init__(self, *, n_hidden: int = 25, activation: str = "relu",
                 max_epochs: int = 1000, max_fail: int = 6, lbfgs_iter: int = 20,
                 lr: float = 1.0, split: tuple = (0.8, 0.1, 0.1), random_state: int = 0,
                 verbose: bool = False):
        super().__init__(n_hidden=n_hidden, activation=activation, max_epochs=max_epochs,
                         max_fail=max_fail, lbfgs_iter=lbfgs_iter, lr=lr, split=split,
                         random_state=random_state, verbose=verbose)

    def _xy_from_log(self, log):
        volts = getattr(log, "volts", None)
        if volts is None or np.asarray(volts).shape != (len(log.u), 3):
            raise ValueError("log has no (N, 3) cord voltages (a PaulLog is needed)")
        idx = inflation_rows(log)
        return np.asarray(volts, float)[idx], np.asarray(log.u, float)[idx]


__all__ = ["InflationFFNN", "ReferenceGenerator", "StateEstimator", "inflation_rows"]
