"""Seed 004's characterisation fits (Section 5.1, eq. 13, Tables 2-3) and eq. (17).

For each chamber i a polynomial of order ``degree`` (6, as in the seed) maps the actuator angle
q_i (deg) to the chamber pressure u_i (bar): u_i = f_i(q_i) = a_i6 q^6 + ... + a_i0, fitted by
least squares to the single-chamber sweeps (ascending and descending together: "the hysteresis
behavior was not taken into account in the fitting"). ``stiffness(q)`` is eq. (17)'s adaptive
parameter k_i(q_i) = df_i/dq_i (bar/deg); ``angles(u)`` inverts f_i on its monotone range (the
forward map, used to read the characterisation back).

Units: q in degrees, u in bar, absolute as commanded. As in the seed's Table 2 the default fits
the pressure above the 0.05 bar preload with a_0 = 0 (``intercept=False``, ``offset_bar``
0.05, added back by ``predict``): the straight module sits at the preload. A fitted a_0
(``intercept=True``) lets the sixth-order curve trade the S-shaped curve's steep start
(stiff near straight, Table 2's slope a_1 is 18x its minimum) against the rest and roughly
doubled the feedforward error on the benchmark's square (theta/phi MAE 11.0/16.2 deg against
5.6/11.1 deg, quick bench, measured).

Data: ``fit(log)`` takes a FiberSPA-v0 characterisation log (softenvs.robots.fiber_spa.synth):
the rows of single-chamber sweeps (one chamber above the preload, the others at it), the last
sample of every hold (steady state), with q_i from the measured tip orientation (the log's
``tip_theta_deg``/``tip_phi_deg``) through eq. (8)'s two-chamber inverse. ``fit(Q, U)`` takes
arrays (n, 3): column i holds chamber i's samples (q_i deg, u_i bar) of its own sweeps.
"""

from __future__ import annotations

import numpy as np

from ..common.base import BaseEstimator


def single_chamber_samples(log, preload: float = 0.05, tol: float = 1e-9):
    """Steady-state samples of the single-chamber sweeps of a FiberSPA characterisation log.

    Returns a list of three (q_deg (n_i,), u_bar (n_i,)) pairs, one per chamber."""
    from softenvs.robots.fiber_spa import kinematics

    u = np.asarray(log.u, float)
    if u.ndim != 2 or u.shape[1] != 3:
        raise ValueError(f"log commands must be (N, 3) pressures (bar), got {u.shape}")
    th, ph = log.meta.get("tip_theta_deg"), log.meta.get("tip_phi_deg")
    if th is None or ph is None or len(th) != len(u) or len(ph) != len(u):
        raise ValueError("log meta needs tip_theta_deg and tip_phi_deg per row (deg), as "
                         "softenvs.robots.fiber_spa.synth writes")
    q = np.degrees(kinematics.configuration_to_actuator(np.radians(np.asarray(th, float)),
                                                        np.radians(np.asarray(ph, float))))
    last = np.r_[np.any(u[1:] != u[:-1], axis=1), True]  # last sample of each hold
    out = []
    for i in range(3):
        others = [j for j in range(3) if j != i]
        sel = last & np.all(np.abs(u[:, others] - preload) < tol, axis=1) & (u[:, i] > preload
                                                                               - tol)
        # exclude the rest block (every chamber at the preload) except as chamber i's q = 0 end
        out.append((q[sel, i], u[sel, i]))
    if any(len(qi) < 8 for qi, _ in out):
        raise ValueError(f"single-chamber sweeps have {[len(a) for a, _ in out]} steady "
                         "samples per chamber; need >= 8 each")
    return out


class CharacterisationFit(BaseEstimator):
    """u_i = f_i(q_i), one polynomial per chamber (module docstring).

    Parameters: degree (6), intercept (False: a_0 = 0 as Table 2; True: a_0 fitted), offset_bar
    (bar, 0.05 the preload: subtracted from u before the fit when intercept is False), preload
    (bar, marks the inactive chambers in a log), random_state (kept for provenance; the
    least-squares fit is deterministic).
    Learned: coef_ (3, degree + 1), highest power first (as Table 2), q_range_ (3, 2) deg of
    the data, residual_std_ (3,) bar (Table 3's "std. dev. of error"), full_scale_ (3,) bar
    (the data's pressure range), provenance_.
    """

    def __init__(self, *, degree: int = 6, intercept: bool = False, offset_bar: float = 0.05,
                 preload: float = 0.05, random_state: int = 0):
        self.degree = degree
        self.intercept = intercept
        self.offset_bar = offset_bar
        self.preload = preload
        self.random_state = random_state

    def fit(self, X, y=None):
        """Fit on a FiberSPA characterisation log or on arrays Q (n, 3) deg, U (n, 3) bar."""
        if int(self.degree) != self.degree or not 1 <= self.degree <= 12:
            raise ValueError(f"degree must be an integer in 1..12, got {self.degree!r}")
        if y is None:
            if not hasattr(X, "u"):
                raise ValueError("fit needs a characterisation log or arrays Q (n, 3), U (n, 3)")
            pairs = single_chamber_samples(X, self.preload)
            source = {"log": X.meta.get("source", "log"), "env": X.meta.get("env")}
        else:
            Q, U = np.asarray(X, float), np.asarray(y, float)
            if Q.ndim != 2 or Q.shape[1] != 3 or Q.shape != U.shape:
                raise ValueError(f"Q and U must both be (n, 3), got {Q.shape} and {U.shape}")
            if not (np.all(np.isfinite(Q)) and np.all(np.isfinite(U))):
                raise ValueError("Q and U contain NaN or inf")
            pairs = [(Q[:, i], U[:, i]) for i in range(3)]
            source = {"arrays": True}
        d = int(self.degree)
        coef, rng_q, res, fs = [], [], [], []
        for qi, ui in pairs:
            if len(qi) < d + 2:
                raise ValueError(f"need more than {d + 1} samples per chamber, got {len(qi)}")
            if np.ptp(qi) <= 0:
                raise ValueError("a chamber's angles do not vary: nothing to fit")
            # scaled Vandermonde least squares (q / q_max) for conditioning, then unscaled
            s = float(np.max(np.abs(qi)))
            V = np.vander(qi / s, d + 1)
            target = ui if self.intercept else ui - self.offset_bar
            if not self.intercept:
                V = V[:, :-1]
            a, *_ = np.linalg.lstsq(V, target, rcond=None)
            if not self.intercept:
                a = np.r_[a, 0.0]
            a = a / s ** np.arange(d, -1, -1)
            coef.append(a)
            rng_q.append([qi.min(), qi.max()])
            fit = np.polyval(a, qi) + (0.0 if self.intercept else self.offset_bar)
            res.append(float(np.std(ui - fit)))
            fs.append(float(np.ptp(ui)))
        self.coef_ = np.array(coef)
        self.q_range_ = np.array(rng_q)
        self.residual_std_ = np.array(res)
        self.full_scale_ = np.array(fs)
        self.provenance_ = self._provenance(source, int(sum(len(q) for q, _ in pairs)))
        return self

    def _q(self, q):
        q = np.asarray(q, float)
        if q.shape[-1:] != (3,) or not np.all(np.isfinite(q)):
            raise ValueError(f"q must be finite with last axis 3 (deg), got shape {q.shape}")
        return q

    def predict(self, q_deg) -> np.ndarray:
        """u (..., 3) bar = f(q) for actuator angles q (..., 3) deg (eq. 13)."""
        self._check_fitted()
        q = self._q(q_deg)
        off = 0.0 if self.intercept else self.offset_bar
        return np.stack([np.polyval(self.coef_[i], q[..., i]) for i in range(3)], -1) + off

    def stiffness(self, q_deg) -> np.ndarray:
        """Eq. (17): k_i(q_i) = df_i/dq_i (bar/deg), shape (..., 3)."""
        self._check_fitted()
        q = self._q(q_deg)
        return np.stack([np.polyval(np.polyder(self.coef_[i]), q[..., i]) for i in range(3)],
                        -1)

    def angles(self, u_bar, n_grid: int = 4001) -> np.ndarray:
        """Forward map q (..., 3) deg for pressures u (..., 3) bar: f_i inverted on the data's q
        range where it increases (clipped to that range)."""
        self._check_fitted()
        u = self._q(u_bar)
        out = np.empty_like(u)
        for i in range(3):
            g = np.linspace(max(self.q_range_[i, 0], 0.0), self.q_range_[i, 1], n_grid)
            f = np.maximum.accumulate(self.predict(np.stack([g] * 3, -1))[:, i])
            out[..., i] = np.interp(u[..., i], f, g)
        return out

    def extreme_stiffness_angles(self, lo_deg: float | None = None, hi_deg=None,
                                 lo_fraction: float = 0.2) -> np.ndarray:
        """(3, 2) deg: for each chamber the q where k_i is smallest and largest over
        [lo_deg, hi_deg] (default: lo_fraction of the data's largest q to that largest q):
        the seed's two tuning points q_min and q_max. The default lower end leaves out the
        preload's dead band near q = 0, where the fitted slope says nothing about stiffness
        (the seed's q_min, 20/20/17 deg, are 22 % of its 92/90/79.5 deg maxima)."""
        self._check_fitted()
        out = np.empty((3, 2))
        for i in range(3):
            a = lo_fraction * self.q_range_[i, 1] if lo_deg is None else lo_deg
            b = self.q_range_[i, 1] if hi_deg is None else hi_deg
            g = np.linspace(a, b, 2001)
            k = np.polyval(np.polyder(self.coef_[i]), g)
            out[i] = g[np.argmin(k)], g[np.argmax(k)]
        return out


__all__ = ["CharacterisationFit", "single_chamber_samples"]
