"""An independent simulator of the flagship robot, for testing the diagnosis on logs we did not make.

It shares no code with softenvs: piecewise-constant-curvature kinematics (closed form, no MuJoCo),
gravity by virtual work on lumped masses, and effects implemented with *other* laws than
softenvs' (Bouc-Wen per chamber instead of a vector play, one-exponential creep on curvature,
crosstalk as a curvature offset, drift as actuator leakage instead of softening, saturating
stiffness, 132 deg chamber spacing, ...). It writes the raw korn2026 EM format: FG-frame
positions in mm, scalar-last quaternions, a rotated and offset base sensor, shuffled letters.
"""

from __future__ import annotations

import csv

import numpy as np

L = [0.021, 0.023]  # segment lengths (m): not softenvs' 22 mm
BASE = 0.034  # base piece (m)
CONN = 0.0035  # connector to the tip sensor (m)
C = [10.5, 11.5]  # curvature per bar of chamber pressure (1/m/bar)
M_SEG = [2.5e-3, 2.5e-3]  # segment masses (kg), lumped at the arc midpoints
M_CONN = [1.0e-3, 2.0e-3]  # connector + sensor masses (kg), at the tip sensors
EI = 2.5e-4  # bending stiffness relating gravity moments to curvature (N m^2)
PAYLOAD_KG = 0.015  # hidden payload (kg): seed 000 tests 5-20 g at the tip
DT, HOLD, REST = 0.5, 6, 35


def _rot(axis, ang):
    axis = np.asarray(axis, float)
    n = np.linalg.norm(axis)
    if n < 1e-15 or abs(ang) < 1e-15:
        return np.eye(3)
    k = axis / n
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(ang) * K + (1 - np.cos(ang)) * K @ K


def _pcc(kappa, length):
    """Tip position and rotation of a constant-curvature arc, curvature vector (kx, ky) 1/m
    meaning bending toward (kx, ky)."""
    k = np.hypot(*kappa)
    if k * length < 1e-12:
        return np.array([0, 0, length]), np.eye(3)
    th = k * length
    d = np.array([kappa[0], kappa[1], 0.0]) / k
    p = (1 - np.cos(th)) / k * d + np.array([0, 0, np.sin(th) / k])
    R = _rot(np.cross([0, 0, 1], d), th)
    return p, R


class ForeignRobot:
    def __init__(self, hidden=(), seed=0):
        self.hidden = set(hidden)
        self.rng = np.random.default_rng(seed)
        ang = np.deg2rad([0, 120, 240])
        if "asymmetry" in self.hidden:
            ang = np.deg2rad([0, 132, 236])
        self.dirs = np.stack([np.cos(ang), np.sin(ang)], 1)
        self.gain = np.array([1, 1.2, 0.8]) if "asymmetry" in self.hidden else np.ones(3)
        self.z = np.zeros(6)  # Bouc-Wen states per chamber (bar)
        self.p_in = np.zeros(6)
        self.kc = None  # creeping curvature state (1/m)

    def pressures(self, p):
        p = np.asarray(p, float)
        if "quantization" in self.hidden:
            p = np.where(p < 0.1, 0.0, np.round(p / 0.12) * 0.12)
        if "hysteresis" in self.hidden:  # Bouc-Wen on each chamber, integrated along the path
            dp = p - self.p_in
            n = 50
            for _ in range(n):
                h = dp / n
                self.z += 0.9 * h - 1.2 * np.abs(h) * self.z - 0.6 * h * np.abs(self.z)
            self.p_in = p
            p = p - 0.35 * self.z
        return p

    def curvatures(self, p, t):
        k = np.zeros((2, 2))
        for s in range(2):
            ps = p[3 * s:3 * s + 3] * self.gain
            k[s] = -C[s] * (ps @ self.dirs)  # bend away from the chambers
            if "stiffening" in self.hidden:
                k[s] /= 1 + 0.35 * ps.sum()
            if "drift" in self.hidden:
                k[s] *= 1 - 0.25 * t / 3600  # leakage: the gain falls over the hour
        if "crosstalk" in self.hidden:
            k0 = k.copy()
            k[1] += 0.15 * (_rot([0, 0, 1], 0.3)[:2, :2] @ k0[0])
            k[0] += 0.12 * k0[1]
        return k

    def _points(self, k):
        """Tip sensor positions (2, 3) and lumped-mass points (3, 3) m for curvatures k (2, 2)."""
        pos, R = np.array([0, 0, BASE]), np.eye(3)
        tips, mids = [], []
        for s in range(2):
            mids.append(pos + R @ _pcc(k[s], L[s] / 2)[0])
            p, r = _pcc(k[s], L[s])
            pos = pos + R @ p
            R = R @ r
            tips.append(pos.copy())
            pos = pos + R @ np.array([0, 0, CONN])
        return np.array(tips), np.array([mids[0], mids[1], tips[0], tips[1]])

    def pose(self, kap, payload=0.0):
        """Tip positions (2, 3) m in the robot frame, gravity along robot +x.

        Constant-curvature statics by virtual work: each segment's curvature k_s (1/m) is a
        generalised coordinate with stiffness EI L_s; the actuation curvature kap is the
        actuation force over that stiffness, and gravity adds J^T W / (EI L_s), J the Jacobian
        (finite differences) of the lumped masses' positions (segments at their midpoints,
        connectors and a payload at the sensors) with respect to k. Solved by fixed-point
        iteration, so the sag changes with the configuration."""
        masses = np.array([M_SEG[0], M_SEG[1], M_CONN[0], M_CONN[1] + payload])
        W = np.zeros((4, 3))
        W[:, 0] = masses * 9.81  # weights along robot +x (N)
        k = kap.copy()
        stiff = EI * np.repeat(L, 2).reshape(2, 2)
        for _ in range(30):
            _, pts = self._points(k)
            gen = np.zeros((2, 2))
            for s in range(2):
                for c in range(2):
                    kk = k.copy()
                    kk[s, c] += 1e-6
                    gen[s, c] = np.sum((self._points(kk)[1] - pts) / 1e-6 * W)
            new = kap + gen / stiff
            if np.abs(new - k).max() < 1e-8:
                break
            k = 0.5 * k + 0.5 * new  # damped: the load's lever shortens as the arm bends
        return self._points(k)[0]

    def run(self, U, seed=0):
        """U (N, 6) bar held per sample -> tip positions (N, 2, 3) m."""
        N = len(U)
        out = np.empty((N, 2, 3))
        cmd = np.zeros(6)
        shown = np.zeros(6)
        for k in range(N):
            if "delay" in self.hidden:
                shown = U[k - 1] if k else np.zeros(6)
            else:
                shown = U[k]
            if np.any(shown != cmd) or k == 0:
                peff = self.pressures(shown)
                cmd = shown.copy()
                self._peff = peff
            kap = self.curvatures(self._peff, k * DT)
            if "creep" in self.hidden:  # seen at the sample, then relaxes over DT
                if self.kc is None:
                    self.kc = kap.copy()
                seen = 0.6 * kap + 0.4 * self.kc
                self.kc = kap + (self.kc - kap) * np.exp(-DT / 0.8)
                kap = seen
            out[k] = self.pose(kap, PAYLOAD_KG if "payload" in self.hidden else 0.0)
        return out


def protocol(n_commands, rng):
    U = np.zeros((n_commands, 6))
    for k in range(n_commands):
        for s in range(2):
            n_act = rng.choice(3, p=[0.05, 0.25, 0.7])
            ch = rng.choice(3, size=n_act, replace=False)
            U[k, 3 * s + ch] = np.round(rng.uniform(0, 1.8, n_act), 2)
    return np.array([np.zeros(6)] * REST + [u for u in U for _ in range(HOLD)])


def write_korn_raw(path, U, tips, rng, noise_mm=0.05):
    """FG frame: a rotated base sensor at an offset; tips 0A distal, 0C proximal, 0B base."""
    Rb = _rot([0.3, -1.0, 0.2], 1.1)
    pb = np.array([-6.0, -49.4, -217.9])
    qb = _mat_to_quat_xyzw(Rb)
    cols = ["time"] + [f"p{i + 1}" for i in range(6)] + ["ks"]
    for s in ("0A", "0B", "0C"):
        cols += [f"{s}_pos_x", f"{s}_pos_y", f"{s}_pos_z", f"{s}_orient_x", f"{s}_orient_y",
                 f"{s}_orient_z", f"{s}_orient_w"]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for k in range(len(U)):
            row = [1.7626e9 + 0.5 * k + rng.normal(0, 1e-4)] + list(U[k]) + [1]
            for s in ("0A", "0B", "0C"):
                if s == "0B":
                    p = pb + rng.normal(0, 0.03, 3)
                else:
                    t = tips[k, 1 if s == "0A" else 0] * 1e3
                    p = pb + Rb @ t + rng.normal(0, noise_mm, 3)
                row += list(p) + list(qb)
            w.writerow(row)


def _mat_to_quat_xyzw(R):
    w = np.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = (R[2, 1] - R[1, 2]) / (4 * w)
    y = (R[0, 2] - R[2, 0]) / (4 * w)
    z = (R[1, 0] - R[0, 1]) / (4 * w)
    return [x, y, z, w]


def make_log(path, hidden=(), n_commands=150, seed=0):
    rng = np.random.default_rng(seed)
    U = protocol(n_commands, rng)
    tips = ForeignRobot(hidden, seed).run(U)
    write_korn_raw(path, U, tips, rng)
    return path
