"""Recursive Segment-wise Crosstalk Compensation (RSCC, seed 000 Sec. IV-B, Fig. 4) and the
CC + geometric pressure mapping baseline of Table IV.

RSCC for a planar distal target (x_d, y_d) (mm from rest):

1. CC redundant IK (eqs. 4-6) -> Z* = (x1, y1, x2, y2): proximal tip (base frame) and distal
   tip (proximal tip frame) displacements;
2. per-segment IK models L_1, L_2 (``SequenceIK``, eq. 3) -> q_1, q_2 (bar);
3. crosstalk models X_1 (distal pressures -> eta_1) and X_2 (proximal pressures -> eta_2)
   (``CrosstalkPredictor``, eq. 7);
4. iterative correction (eq. 8): (x, y)_i^(h) = (x, y)_i^(0) - eta_i^(h-1), h = 1..H, each
   corrected target re-run through L_i and X_j; q^(H) is deployed (H = 4).

The four models are trained on two single-segment logs (each segment actuated alone, 500
commands each in the paper): the proximal-only log trains L_1 (s1 -> q1) and X_2 (q1 -> eta_2 =
s2), the distal-only log trains L_2 (s2 -> q2) and X_1 (q2 -> eta_1 = s1). Histories along a
path are the previously deployed (corrected) targets and pressures.
"""

from __future__ import annotations

import numpy as np

from ..common.base import BaseEstimator, seeded
from ..common.data import make_windows, settle, state_features
from .baselines import GeometricIK
from .cc import CCRedundantIK, Geometry, bend_angle
from .crosstalk import CrosstalkPredictor
from .ik import SequenceIK
from .nets import LSTMNet, NumpyLSTM
from .segments import DISTAL, PROXIMAL, active_segments, segment_states


def split_logs(logs) -> dict[str, list]:
    """Logs by what they actuate: {"proximal": [...], "distal": [...], "both": [...]}."""
    from softenvs.logs import Log

    if isinstance(logs, Log):
        logs = [logs]
    out = {"proximal": [], "distal": [], "both": []}
    for lg in logs:
        act = active_segments(lg.u)
        key = {(0,): "proximal", (1,): "distal"}.get(tuple(act), "both")
        out[key].append(lg)
    return out


class _TwoSegmentPipeline(BaseEstimator):
    """Shared parts: the single-segment datasets, theta_max, the CC optimiser and paths."""

    def _single_segment_data(self, logs):
        groups = split_logs(logs)
        if not groups["proximal"] or not groups["distal"]:
            raise ValueError("needs at least one proximal-only and one distal-only log "
                             f"(got {len(groups['proximal'])} and {len(groups['distal'])})")
        g = Geometry(*self.geometry)
        st1 = settle(groups["proximal"], traj_len=self.traj_len)
        st2 = settle(groups["distal"], traj_len=self.traj_len)
        s1a, s2a = segment_states(st1, g)
        s1b, s2b = segment_states(st2, g)
        self.rest_ = {r: (st1.rest[r] + st2.rest[r]) / 2 for r in (PROXIMAL, DISTAL)}
        th1 = bend_angle(np.linalg.norm(s1a, axis=1), g.L1).max()
        th2 = bend_angle(np.linalg.norm(s2b, axis=1), g.L2).max()
        self.theta_max_ = (np.asarray(self.theta_max, float) * np.ones(2)
                           if self.theta_max is not None else np.array([th1, th2]))
        source = {"proximal": st1.provenance(), "distal": st2.provenance()}
        return st1, st2, s1a, s2a, s1b, s2b, source

    def cc_solver(self, method: str = "newton") -> CCRedundantIK:
        """The eq. (6) optimiser (``CCRedundantIK``; ``method`` "newton" or "slsqp")."""
        self._check_fitted()
        if getattr(self, "_cc", None) is None:
            self._cc = {}
        if method not in self._cc:
            self._cc[method] = CCRedundantIK(self.theta_max_, s_shape=self.s_shape,
                                             reg=self.reg, geometry=Geometry(*self.geometry),
                                             method=method)
        return self._cc[method]

    def segment_targets(self, targets, z_refs=None, method: str = "newton") -> np.ndarray:
        """Z* (T, 4) mm for distal targets (T, 2) mm from rest (eq. 6, warm-started)."""
        return self.cc_solver(method).solve_path(np.asarray(targets, float).reshape(-1, 2),
                                                 z_refs)

    def to_rel(self, pos, role: str = DISTAL) -> np.ndarray:
        """Measured positions (..., 3) mm -> planar displacement (..., 2) mm from rest."""
        self._check_fitted()
        return np.asarray(pos, float)[..., :2] - self.rest_[role][:2]


class RSCC(_TwoSegmentPipeline):
    """The RSCC pipeline. ``m`` history of every model; ``H`` correction iterations; ``arch``
    of the IK models; ``epochs`` for all four models; ``ik_params``/``xt_params``: extra
    SequenceIK/CrosstalkPredictor parameters (e.g. lr); ``s_shape``, ``theta_max`` (rad, per
    segment; default the largest bend in the training data), ``reg`` of the CC optimiser;
    ``geometry`` (L1, L2, c) mm; ``p_max`` bar."""

    def __init__(self, m: int = 2, H: int = 4, arch: str = "lstm", epochs: int = 300,
                 ik_params: dict | None = None, xt_params: dict | None = None,
                 s_shape: bool = False, theta_max=None, reg: float = 1e-3,
                 geometry=(22.0, 22.0, 3.0), traj_len: int = 50, val_fraction: float = 0.1,
                 p_max: float = 1.8, random_state: int | None = 0, verbose: bool = True):
        self.m = m
        self.H = H
        self.arch = arch
        self.epochs = epochs
        self.ik_params = ik_params
        self.xt_params = xt_params
        self.s_shape = s_shape
        self.theta_max = theta_max
        self.reg = reg
        self.geometry = geometry
        self.traj_len = traj_len
        self.val_fraction = val_fraction
        self.p_max = p_max
        self.random_state = random_state
        self.verbose = verbose

    def fit(self, logs, y=None):
        """Fit on a proximal-only and a distal-only log (a list; other logs are ignored)."""
        self._cc = self._fast = None
        st1, st2, s1a, s2a, s1b, s2b, source = self._single_segment_data(logs)
        base = 0 if self.random_state is None else int(self.random_state)
        common = dict(m=self.m, epochs=self.epochs, val_fraction=self.val_fraction,
                      traj_len=self.traj_len, verbose=self.verbose)
        ikp = {**common, "arch": self.arch, "input": "U", "p_max": self.p_max,
               **(self.ik_params or {})}
        xtp = {**common, "geometry": tuple(self.geometry), **(self.xt_params or {})}
        with seeded(self.random_state):
            W, Y, G, _ = make_windows(s1a, st1.u[:, 0:3], st1.traj, self.m, ikp.get("input", "U"))
            self.ik1_ = SequenceIK(**ikp, random_state=base).fit(W, Y, G)
            W, Y, G, _ = make_windows(s2b, st2.u[:, 3:6], st2.traj, self.m, ikp.get("input", "U"))
            self.ik2_ = SequenceIK(**ikp, random_state=base + 1).fit(W, Y, G)
            W, Y, G, _ = make_windows(st1.u[:, 0:3], s2a, st1.traj, self.m, "raw")
            self.xt2_ = CrosstalkPredictor("p2d", **xtp, random_state=base + 2).fit(W, Y, G)
            W, Y, G, _ = make_windows(st2.u[:, 3:6], s1b, st2.traj, self.m, "raw")
            self.xt1_ = CrosstalkPredictor("d2p", **xtp, random_state=base + 3).fit(W, Y, G)
        self.provenance_ = self._provenance(source, len(st1) + len(st2))
        return self

    def stream(self, H: int | None = None, backend: str = "numpy") -> "RSCCStream":
        """An online controller: one command per call, keeping the histories (and the
        optimiser's warm start) between calls; starts with the robot at rest. ``backend``
        "numpy" (default, the fast path): the four nets through ``NumpyLSTM`` (LSTM models;
        other archs use torch) and eq. (6) by Newton (``CCRedundantIK`` method "newton");
        "torch": the reference, torch nets and SLSQP. Both give the same pressures within
        numerical tolerance (tests/agents/test_rscc.py; agents/README.md "Latency")."""
        self._check_fitted()
        if backend not in ("numpy", "torch"):
            raise ValueError(f"backend must be 'numpy' or 'torch', got {backend!r}")
        fast = self._numpy_models() if backend == "numpy" else None
        return RSCCStream(self, self.H if H is None else int(H), fast,
                          "newton" if backend == "numpy" else "slsqp")

    def _numpy_models(self):
        """(IK pair [L_1, L_2], crosstalk pair [X_1, X_2]) as ``NumpyLSTM`` s, exported once
        from the fitted torch nets; None (torch then) unless they are LSTMs of one shape per
        pair with U inputs and the pipeline's m (``ik_params`` may change either)."""
        key = tuple(id(getattr(self, k).net_) for k in ("ik1_", "ik2_", "xt1_", "xt2_"))
        cache = getattr(self, "_fast", None)
        if cache is not None and cache[0] == key:
            return cache[1]
        fast = None
        pairs = ((self.ik1_, self.ik2_), (self.xt1_, self.xt2_))
        if (all(isinstance(e.net_, LSTMNet) and e.m == self.m for p in pairs for e in p)
                and self.ik1_.input == self.ik2_.input == "U"):
            try:
                fast = tuple(NumpyLSTM([e.net_ for e in p], [e.x_mean_ for e in p],
                                       [e.x_std_ for e in p], [e.y_mean_ for e in p],
                                       [e.y_std_ for e in p]) for p in pairs)
            except ValueError:
                fast = None
        self._fast = (key, fast)
        return fast

    def predict_path(self, targets=None, z=None, H: int | None = None,
                     return_info: bool = False, backend: str = "numpy"):
        """Pressures (T, 6) bar for distal targets (T, 2) mm from rest, or for given segment
        targets z (T, 4) mm (skipping the optimiser). ``H`` overrides the iteration count.
        With ``return_info`` also returns {"Z": (T, 4), "targets": (T, H+1, 4) corrected
        segment targets, "q": (T, H+1, 6), "eta": (T, H+1, 4) predicted offsets}.
        ``backend``: see ``stream``."""
        st = self.stream(H, backend)
        Z = (self.segment_targets(targets, method=st.cc_method) if z is None
             else np.asarray(z, float).reshape(-1, 4))
        recs = [st.command(z=zk) for zk in Z]
        Q = np.array([r["q"][-1] for r in recs]).reshape(len(Z), 6)
        if return_info:
            return Q, {"Z": Z, **{k: np.array([r[k] for r in recs]).reshape(
                (len(Z), st.H + 1, -1)) for k in ("targets", "q", "eta")}}
        return Q


class RSCCStream:
    """Online RSCC (``RSCC.stream``): ``command(target)`` -> pressures (6,) bar for one distal
    target (2,) mm from rest, or ``command(z=...)`` for segment targets (4,) mm. The returned
    record holds the corrected targets, pressures and offsets of every iteration h = 0..H.
    ``fast``: ``RSCC._numpy_models()`` pairs (None: the torch nets); ``cc_method`` of eq. 6."""

    def __init__(self, rscc: RSCC, H: int, fast=None, cc_method: str = "newton"):
        if H < 0:
            raise ValueError(f"H must be >= 0, got {H}")
        self.rscc, self.H, self.fast = rscc, H, fast
        self.cc_method = cc_method
        self.hist = {"a1": [], "a2": [], "q1": [], "q2": []}
        self.z_prev = None

    def _past(self, key):
        h = self.hist[key]
        return np.array(h[-(self.rscc.m + 1):]) if h else None

    def command(self, target=None, z=None) -> dict:
        r = self.rscc
        if z is None:
            sol = r.cc_solver(self.cc_method).solve(target, z0=self.z_prev)
            z = sol.Z
        z = np.asarray(z, float).reshape(4)
        self.z_prev = z
        if self.fast is not None:
            return self._command_numpy(z)
        z1, z2 = z[:2], z[2:]
        eta1 = eta2 = np.zeros(2)
        rec = {"Z": z, "targets": [], "q": [], "eta": []}
        for h in range(self.H + 1):
            a1, a2 = z1 - eta1, z2 - eta2  # eq. (8); h = 0: eta = 0
            q1 = r.ik1_.predict_path(a1[None], history=self._past("a1"))[0]
            q2 = r.ik2_.predict_path(a2[None], history=self._past("a2"))[0]
            eta1 = r.xt1_.predict_path(q2[None], history=self._past("q2"))[0]
            eta2 = r.xt2_.predict_path(q1[None], history=self._past("q1"))[0]
            rec["targets"].append(np.r_[a1, a2])
            rec["q"].append(np.r_[q1, q2])
            rec["eta"].append(np.r_[eta1, eta2])
        for key, v in (("a1", a1), ("a2", a2), ("q1", q1), ("q2", q2)):
            self.hist[key].append(v)
        rec["q_final"] = np.r_[q1, q2]
        return rec

    def _padded(self, keys, n: int, d: int) -> np.ndarray:
        """The last n entries of the histories ``keys`` (len(keys), n, d), zeros (rest, vented)
        before the first command."""
        out = np.zeros((len(keys), n, d))
        for i, k in enumerate(keys):
            h = self.hist[k][max(0, len(self.hist[k]) - n):] if n else []
            if h:
                out[i, n - len(h):] = h
        return out

    def _command_numpy(self, z) -> dict:
        """The loop of ``command`` on ``NumpyLSTM`` pairs: the windows' history steps (eqs. 2,
        3, 7) are fixed within a command, so they run once and each of the H+1 iterations only
        re-runs the newest step of the IK pair (L_1, L_2) and the crosstalk pair (X_1, X_2)."""
        r = self.rscc
        ik, xt = self.fast
        m, p_max = r.m, np.array([r.ik1_.p_max, r.ik2_.p_max])[:, None]
        X = state_features(self._padded(("a1", "a2"), m + 1, 2))  # (2, m+1, 4): X_{k-m-1..k-1}
        st_ik = ik.prefix(np.concatenate([X[:, :-1], np.diff(X, axis=1)], axis=-1))
        st_xt = xt.prefix(self._padded(("q2", "q1"), m, 3))
        x_prev = X[:, -1]
        zz = z.reshape(2, 2)
        eta = np.zeros((2, 2))
        targets, qs, etas = [], [], []
        for _ in range(self.H + 1):
            a = zz - eta  # eq. (8); h = 0: eta = 0
            u = np.concatenate([x_prev, state_features(a) - x_prev], axis=1)
            q = np.minimum(np.maximum(ik.last(u, st_ik), 0.0), p_max)  # (2, 3) bar: q_1, q_2
            eta = xt.last(q[::-1], st_xt)  # X_1(q_2) -> eta_1, X_2(q_1) -> eta_2
            targets.append(a.reshape(4))
            qs.append(q.reshape(6))
            etas.append(eta.reshape(4))
        for key, v in (("a1", a[0]), ("a2", a[1]), ("q1", q[0]), ("q2", q[1])):
            self.hist[key].append(v)
        return {"Z": z, "targets": targets, "q": qs, "eta": etas, "q_final": qs[-1]}


class CCGeometric(_TwoSegmentPipeline):
    """CC + geometric pressure mapping [2] for two segments (Table IV "CC+"): the same CC
    optimiser, then a static ``GeometricIK`` per segment (fitted on the single-segment logs),
    no hysteresis memory and no crosstalk compensation."""

    def __init__(self, s_shape: bool = False, theta_max=None, reg: float = 1e-3,
                 geometry=(22.0, 22.0, 3.0), traj_len: int = 50, val_fraction: float = 0.1,
                 p_max: float = 1.8, random_state: int | None = 0, verbose: bool = False):
        self.s_shape = s_shape
        self.theta_max = theta_max
        self.reg = reg
        self.geometry = geometry
        self.traj_len = traj_len
        self.val_fraction = val_fraction
        self.p_max = p_max
        self.random_state = random_state
        self.verbose = verbose

    def fit(self, logs, y=None):
        self._cc = None
        st1, st2, s1a, _, _, s2b, source = self._single_segment_data(logs)
        g = Geometry(*self.geometry)
        kw = dict(traj_len=self.traj_len, val_fraction=self.val_fraction, p_max=self.p_max,
                  random_state=self.random_state)
        W, Y, G, _ = make_windows(s1a, st1.u[:, 0:3], st1.traj, 0, "X")
        self.geo1_ = GeometricIK(length=g.L1, **kw).fit(W, Y, G)
        W, Y, G, _ = make_windows(s2b, st2.u[:, 3:6], st2.traj, 0, "X")
        self.geo2_ = GeometricIK(length=g.L2, **kw).fit(W, Y, G)
        self.provenance_ = self._provenance(source, len(st1) + len(st2))
        return self

    def predict_path(self, targets=None, z=None) -> np.ndarray:
        """Pressures (T, 6) bar for distal targets (T, 2) mm, or segment targets z (T, 4)."""
        self._check_fitted()
        Z = self.segment_targets(targets) if z is None else np.asarray(z, float).reshape(-1, 4)
        return np.concatenate([self.geo1_.predict_path(Z[:, :2]),
                               self.geo2_.predict_path(Z[:, 2:])], axis=1)


__all__ = ["RSCC", "RSCCStream", "CCGeometric", "split_logs"]
