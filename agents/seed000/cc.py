"""Constant-curvature (CC) kinematics and the redundant two-segment IK of seed 000 (eqs. 4-6).

Conventions (all lengths mm, angles rad): the rest pose is taken as the straight pose, so a
segment's state (x, y) is its tip displacement from rest, in the base frame for segment 1 and in
segment 1's tip frame for segment 2. Under CC a tip displacement of radius r = |(x, y)| means a
bending angle theta with r = L (1 - cos theta) / theta, bending plane phi = atan2(y, x), axial
position z = L sin(theta) / theta, and tip rotation R = Rodrigues(axis (-sin phi, cos phi, 0),
theta) (the standard CC map). The distal tip (eq. 5) is p1 + R1 (x2, y2, c + z2), c being the rigid
connector between the proximal tip sensor and segment 2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

THETA_LIMIT = 2.0  # rad: r(theta) is monotonic below ~2.33 rad, far beyond these robots


def bend_radius(theta, L: float):
    """Planar tip displacement (mm) of a CC segment of length L (mm) bent by theta (rad)."""
    th = np.asarray(theta, float)
    small = np.abs(th) < 1e-4
    safe = np.where(small, 1.0, th)
    return np.where(small, L * (th / 2 - th ** 3 / 24), L * (1 - np.cos(safe)) / safe)


def bend_angle(r, L: float):
    """Inverse of ``bend_radius``: bending angle (rad) for a tip displacement r (mm), r >= 0."""
    r = np.abs(np.asarray(r, float))
    th = 2.0 * r / L
    for _ in range(8):  # Newton on f(th) = L (1 - cos th)/th - r, from the small-angle guess
        small = th < 1e-4
        s = np.where(small, 1.0, th)
        f = np.where(small, L * (th / 2 - th ** 3 / 24), L * (1 - np.cos(s)) / s) - r
        df = np.where(small, L * (0.5 - th ** 2 / 8),
                      L * (s * np.sin(s) - (1 - np.cos(s))) / s ** 2)
        th = np.clip(th - f / df, 0.0, THETA_LIMIT)
    return th


def cc_rotation(theta, phi) -> np.ndarray:
    """Tip rotation (..., 3, 3) of a CC segment bent by theta (rad) in the plane phi (rad)."""
    theta, phi = np.broadcast_arrays(np.asarray(theta, float), np.asarray(phi, float))
    k = np.stack([-np.sin(phi), np.cos(phi), np.zeros_like(phi)], axis=-1)
    K = np.zeros(theta.shape + (3, 3))
    K[..., 0, 1], K[..., 0, 2] = -k[..., 2], k[..., 1]
    K[..., 1, 0], K[..., 1, 2] = k[..., 2], -k[..., 0]
    K[..., 2, 0], K[..., 2, 1] = -k[..., 1], k[..., 0]
    s, c = np.sin(theta)[..., None, None], np.cos(theta)[..., None, None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def cc_state(xy, L: float):
    """(theta, phi, z) of a CC segment whose tip is displaced by xy (..., 2) mm."""
    xy = np.asarray(xy, float)
    r = np.hypot(xy[..., 0], xy[..., 1])
    th = bend_angle(r, L)
    phi = np.arctan2(xy[..., 1], xy[..., 0])
    s = np.where(th < 1e-8, 1.0, th)
    z = np.where(th < 1e-8, L, L * np.sin(s) / s)
    return th, phi, z


def _scalar_state(r: float, L: float) -> tuple[float, float]:
    """(theta, z) for a scalar tip displacement r (mm): math-module Newton of ``bend_angle``."""
    th = 2.0 * r / L
    if th < 1e-6:
        return th, L
    for _ in range(8):
        s, c = math.sin(th), math.cos(th)
        f = L * (1 - c) / th - r
        df = L * (th * s - (1 - c)) / (th * th)
        nxt = min(max(th - f / df, 1e-9), THETA_LIMIT)
        if abs(nxt - th) < 1e-13:
            th = nxt
            break
        th = nxt
    return th, L * math.sin(th) / th


def _dtheta_dh(th: float, L: float) -> tuple[float, float]:
    """(dz/dr, dtheta/dr) of a CC segment at bend th (rad): axial position z = L sin th / th
    and tip displacement r = L (1 - cos th) / th (mm), series below th = 1e-2 rad."""
    if th < 1e-2:
        t2 = th * th
        den = t2 / 2 - t2 * t2 / 8 + t2 ** 3 / 144  # th sin th - (1 - cos th)
        num = th * t2 * (-1.0 / 3 + t2 / 30 - t2 * t2 / 840)  # th cos th - sin th
        if th < 1e-12:
            return 0.0, 2.0 / L
        return num / den, t2 / (L * den)
    s, c = math.sin(th), math.cos(th)
    den = th * s - (1 - c)
    return (th * c - s) / den, th * th / (L * den)


@dataclass(frozen=True)
class Geometry:
    """Two-segment CC geometry (mm): soft lengths L1, L2 and the rigid connector c between the
    proximal tip sensor and the start of segment 2."""

    L1: float = 22.0
    L2: float = 22.0
    c: float = 3.0

    @classmethod
    def from_robot(cls, robot) -> "Geometry":
        segs = robot.segments
        L2 = segs[1].length if len(segs) > 1 else segs[0].length
        return cls(segs[0].length * 1e3, L2 * 1e3, robot.connector_length * 1e3)

    def as_tuple(self) -> tuple[float, float, float]:
        return (float(self.L1), float(self.L2), float(self.c))

    @property
    def gain(self) -> float:
        """Small-angle ratio of distal to proximal tip displacement for a proximal bend alone."""
        return 1.0 + 2.0 * (self.c + self.L2) / self.L1

    def rotation1(self, z1) -> np.ndarray:
        th, phi, _ = cc_state(z1, self.L1)
        return cc_rotation(th, phi)

    def distal_tip(self, Z) -> np.ndarray:
        """Eq. (5): distal tip displacement (..., 3) mm from rest for Z = (x1, y1, x2, y2)."""
        Z = np.asarray(Z, float)
        z1, z2 = Z[..., 0:2], Z[..., 2:4]
        th1, phi1, h1 = cc_state(z1, self.L1)
        _, _, h2 = cc_state(z2, self.L2)
        R1 = cc_rotation(th1, phi1)
        p1 = np.concatenate([z1, h1[..., None]], axis=-1)
        v = np.concatenate([z2, (self.c + h2)[..., None]], axis=-1)
        rest = np.array([0.0, 0.0, self.L1 + self.c + self.L2])
        return p1 + np.einsum("...ij,...j->...i", R1, v) - rest

    def distal_tip_xy(self, x1: float, y1: float, x2: float, y2: float) -> tuple[float, float]:
        """Scalar fast path of ``distal_tip`` (planar part), for the optimiser."""
        th1, h1 = _scalar_state(math.hypot(x1, y1), self.L1)
        _, h2 = _scalar_state(math.hypot(x2, y2), self.L2)
        r1 = math.hypot(x1, y1)
        if r1 < 1e-12:
            return x1 + x2, y1 + y2
        cp, sp = x1 / r1, y1 / r1
        st, ct = math.sin(th1), math.cos(th1)
        v3 = self.c + h2
        # R1 v for the axis k = (-sin phi, cos phi, 0): planar rows of Rodrigues' matrix
        a = cp * x2 + sp * y2  # component along the bending direction
        xr = x2 + (ct - 1.0) * a * cp + st * cp * v3
        yr = y2 + (ct - 1.0) * a * sp + st * sp * v3
        return x1 + xr, y1 + yr

    def distal_tip_xy_jac(self, x1: float, y1: float, x2: float, y2: float):
        """``distal_tip_xy`` and its Jacobian G (2, 4) (d(x, y)/d(x1, y1, x2, y2)), analytic.

        With u = z1/r1, A = cos th1 - 1, B = sin th1, v3 = c + h2(r2) the tip is
        z1 + z2 + s u, s = A (u . z2) + B v3, so dtip/dz2 = I + u (A u + B h2' z2/r2)^T and
        dtip/dz1 = I + u ds/dz1^T + s (I - u u^T)/r1, ds/dz1 = (A' (u . z2) + B' v3) u
        + A (z2 - (u . z2) u)/r1 (' = d/dr through dth/dr, small-angle series below 1e-2 rad;
        at r1 = 0 the limit (1 + 2 v3/L1) I)."""
        r1, r2 = math.hypot(x1, y1), math.hypot(x2, y2)
        th1, _ = _scalar_state(r1, self.L1)
        th2, h2 = _scalar_state(r2, self.L2)
        _, dth1 = _dtheta_dh(th1, self.L1)
        dh2_over_r2 = _dtheta_dh(th2, self.L2)[0] if r2 > 1e-9 else -4.0 / (3.0 * self.L2)
        if r2 > 1e-9:
            dh2_over_r2 /= r2
        v3 = self.c + h2
        G = np.zeros((2, 4))
        if r1 < 1e-9:
            k = 1.0 + 2.0 * v3 / self.L1
            G[0, 0] = G[1, 1] = k
            G[0, 2] = G[1, 3] = 1.0
            return x1 + x2, y1 + y2, G
        ux, uy = x1 / r1, y1 / r1
        A, B = math.cos(th1) - 1.0, math.sin(th1)
        Ad, Bd = -B * dth1, math.cos(th1) * dth1
        a = ux * x2 + uy * y2
        sc = A * a + B * v3
        # d s / d z2 and d s / d z1
        s2x, s2y = A * ux + B * dh2_over_r2 * x2, A * uy + B * dh2_over_r2 * y2
        k1 = Ad * a + Bd * v3
        s1x = k1 * ux + A * (x2 - a * ux) / r1
        s1y = k1 * uy + A * (y2 - a * uy) / r1
        q = sc / r1
        G[0, 0] = 1.0 + ux * s1x + q * (1.0 - ux * ux)
        G[0, 1] = ux * s1y - q * ux * uy
        G[1, 0] = uy * s1x - q * ux * uy
        G[1, 1] = 1.0 + uy * s1y + q * (1.0 - uy * uy)
        G[0, 2], G[0, 3] = 1.0 + ux * s2x, ux * s2y
        G[1, 2], G[1, 3] = uy * s2x, 1.0 + uy * s2y
        return x1 + x2 + sc * ux, y1 + y2 + sc * uy, G

    def local_distal(self, p1_rel, p2_rel, o2) -> np.ndarray:
        """Distal tip displacement (..., 3) mm in the proximal tip frame from measured positions
        relative to rest (base frame), o2 = rest offset from proximal to distal tip (3,) mm:
        R1^T (p2 - p1) - o2, with R1 estimated from the proximal displacement by CC."""
        p1_rel, p2_rel = np.asarray(p1_rel, float), np.asarray(p2_rel, float)
        R1 = self.rotation1(p1_rel[..., :2])
        d = p2_rel - p1_rel + o2
        return np.einsum("...ji,...j->...i", R1, d) - o2


@dataclass
class CCSolution:
    """Z (4,) = (x1, y1, x2, y2) mm; residual (mm) between eq. (5)'s tip and the target; theta,
    phi (2,) rad per segment; success of the optimiser; constraint values (each >= 0 when
    satisfied, equality ones ~0); method, the solver that produced Z ("newton" | "slsqp")."""

    Z: np.ndarray
    residual: float
    theta: np.ndarray
    phi: np.ndarray
    success: bool
    constraints: dict
    method: str = "slsqp"


class CCRedundantIK:
    """Eq. (6): Z* = argmin J(Z) = |P_xy(tip(Z)) - (x_d, y_d)|^2 (mm^2) subject to

    1. theta_i <= theta_max_i (rad), i = 1, 2;
    2. (s_shape) phi_2 = phi_1 + pi: x1 y2 - y1 x2 = 0 and x1 x2 + y1 y2 <= 0;
    3. (s_shape) reachable boundary: (p_s - p_d) . p_d > 0 with p_s the tip for (x2, y2) = 0,
       i.e. the target lies inside the unbent-distal reference, so the distal segment bends back.
       The paper prints (p_s - p_d) . (-p_d) > 0, which no S-shape satisfies (with phi_2 =
       phi_1 + pi the distal bend always pulls the tip back toward the axis); we read it as the
       sign slip it must be and keep the stated meaning;
    4. (s_shape) proximal bends toward the target: x1 x_d + y1 y_d > 0.

    The problem is redundant (4 unknowns, 2 equations); ``reg`` (dimensionless) adds
    reg * sum_i w_i |z_i - z_ref,i|^2 (mm^2) as a tie-break (``reg_weights`` w per segment): by
    default z_ref = 0 and w = (1, 1) (least bending); with ``s_shape`` z_ref puts the proximal
    at radius r(theta_max_1) toward the target and w = (100, 1), so theta_max_1 sets the
    proximal circle as in the paper's S-shaped trajectories. With reg = 1e-3 the tip residual on
    reachable targets is ~1 um (S-shape: up to ~20 um near its limits).

    ``method``: "newton" (default) solves the problem without the S-shape by damped Gauss-Newton
    on the exact gradient (analytic Jacobian of eq. 5) from the warm start, ~10x faster than
    SLSQP (agents/README.md, Latency); when its optimum is not strictly inside the theta_max
    circles (an active constraint), it does not converge, or ``s_shape`` is set, SLSQP solves
    instead. It reaches the stationary point SLSQP stops near (they differ by SLSQP's stopping
    tolerance, < 1e-3 mm in Z here), with a J never above SLSQP's.
    "slsqp": always SLSQP (the reference).
    """

    def __init__(self, theta_max=(0.35, 0.35), s_shape: bool = False, reg: float = 1e-3,
                 reg_weights=None, geometry: Geometry = Geometry(), margin: float = 1e-6,
                 max_iter: int = 200, method: str = "newton"):
        if method not in ("newton", "slsqp"):
            raise ValueError(f"method must be 'newton' or 'slsqp', got {method!r}")
        self.method = method
        tm = np.broadcast_to(np.asarray(theta_max, float), (2,)).copy()
        if np.any(tm <= 0) or np.any(tm >= THETA_LIMIT):
            raise ValueError(f"theta_max must lie in (0, {THETA_LIMIT}) rad, got {tm}")
        self.theta_max = tm
        self.s_shape = bool(s_shape)
        self.reg = float(reg)
        self.reg_weights = (np.array([100.0, 1.0]) if reg_weights is None and s_shape else
                            np.ones(2) if reg_weights is None else
                            np.broadcast_to(np.asarray(reg_weights, float), (2,)).copy())
        self.geometry = geometry
        self.margin = float(margin)
        self.max_iter = int(max_iter)
        self.r_max = np.array([float(bend_radius(tm[0], geometry.L1)),
                               float(bend_radius(tm[1], geometry.L2))])

    def tip(self, Z) -> np.ndarray:
        """Planar distal tip displacement (..., 2) mm (eq. 5)."""
        return self.geometry.distal_tip(Z)[..., :2]

    def constraint_values(self, Z, target) -> dict:
        """Each constraint of eq. (6) as a value that is >= 0 when it holds (``phi`` ~ 0)."""
        Z = np.asarray(Z, float)
        pd = np.asarray(target, float)
        z1, z2 = Z[:2], Z[2:]
        out = {"theta1": self.r_max[0] ** 2 - z1 @ z1, "theta2": self.r_max[1] ** 2 - z2 @ z2}
        if self.s_shape:
            ps = self.tip(np.r_[z1, 0.0, 0.0])
            out["phi"] = z1[0] * z2[1] - z1[1] * z2[0]
            out["phi_opposite"] = -(z1 @ z2)
            out["reach"] = (ps - pd) @ pd
            out["toward"] = z1 @ pd
        return out

    def satisfied(self, Z, target, tol: float = 1e-6) -> bool:
        c = self.constraint_values(Z, target)
        ok = all(v >= -tol for k, v in c.items() if k != "phi")
        return ok and abs(c.get("phi", 0.0)) <= max(tol, 1e-6 * (1 + np.linalg.norm(Z) ** 2))

    def default_ref(self, target) -> np.ndarray:
        """Tie-break reference: 0 (least bending), or with ``s_shape`` the proximal bent to
        theta_max_1 toward the target (the S-shape whose proximal radius theta_max_1 sets)."""
        if not self.s_shape:
            return np.zeros(4)
        pd = np.asarray(target, float)
        n = np.linalg.norm(pd)
        u = pd / n if n > 1e-9 else np.array([1.0, 0.0])
        return np.r_[self.r_max[0] * u, 0.0, 0.0]

    def initial_guess(self, target) -> np.ndarray:
        pd = np.asarray(target, float)
        a = self.geometry.gain
        if not self.s_shape:
            return np.r_[a * pd, pd] / (a * a + 1)
        n = np.linalg.norm(pd)
        u = pd / n if n > 1e-9 else np.array([1.0, 0.0])
        r1 = min(0.9 * self.r_max[0], max(1.3 * n / a, 0.2 * self.r_max[0]))
        z1 = r1 * u
        return np.r_[z1, (n - a * r1) * u]

    def solve(self, target, z0=None, z_ref=None) -> CCSolution:
        """Optimal Z for a planar distal target (x_d, y_d) (mm, relative to rest)."""
        pd = np.asarray(target, float).reshape(2)
        xd, yd = float(pd[0]), float(pd[1])
        ref = self.default_ref(pd) if z_ref is None else np.asarray(z_ref, float).reshape(4)
        x0 = self.initial_guess(pd) if z0 is None else np.asarray(z0, float).reshape(4)
        g, rm = self.geometry, self.r_max
        w1, w2 = (self.reg * float(w) for w in self.reg_weights)
        if self.method == "newton" and not self.s_shape:
            Z = self._newton(pd, x0, ref, np.array([w1, w1, w2, w2]))
            if Z is not None:
                return self._solution(Z, pd, True, "newton")
        r0, r1_, r2_, r3_ = (float(v) for v in ref)

        def J(Z):
            x, y = g.distal_tip_xy(Z[0], Z[1], Z[2], Z[3])
            return ((x - xd) ** 2 + (y - yd) ** 2
                    + w1 * ((Z[0] - r0) ** 2 + (Z[1] - r1_) ** 2)
                    + w2 * ((Z[2] - r2_) ** 2 + (Z[3] - r3_) ** 2))

        def reach(Z):
            x, y = g.distal_tip_xy(Z[0], Z[1], 0.0, 0.0)
            return (x - xd) * xd + (y - yd) * yd - eps

        eps = self.margin
        cons = [{"type": "ineq", "fun": lambda Z: rm[0] ** 2 - Z[0] ** 2 - Z[1] ** 2,
                 "jac": lambda Z: np.array([-2 * Z[0], -2 * Z[1], 0.0, 0.0])},
                {"type": "ineq", "fun": lambda Z: rm[1] ** 2 - Z[2] ** 2 - Z[3] ** 2,
                 "jac": lambda Z: np.array([0.0, 0.0, -2 * Z[2], -2 * Z[3]])}]
        if self.s_shape:
            cons += [
                {"type": "eq", "fun": lambda Z: Z[0] * Z[3] - Z[1] * Z[2],
                 "jac": lambda Z: np.array([Z[3], -Z[2], -Z[1], Z[0]])},
                {"type": "ineq", "fun": lambda Z: -(Z[0] * Z[2] + Z[1] * Z[3]),
                 "jac": lambda Z: -np.array([Z[2], Z[3], Z[0], Z[1]])},
                {"type": "ineq", "fun": reach},
                {"type": "ineq", "fun": lambda Z: Z[0] * xd + Z[1] * yd - eps,
                 "jac": lambda Z: np.array([xd, yd, 0.0, 0.0])},
            ]
        res = minimize(J, x0, method="SLSQP", constraints=cons,
                       options={"maxiter": self.max_iter, "ftol": 1e-12})
        return self._solution(np.asarray(res.x, float), pd, bool(res.success), "slsqp")

    def _solution(self, Z, pd, success: bool, method: str) -> CCSolution:
        g = self.geometry  # scalar math (``cc_state``'s array path costs ~0.1 ms a call)
        th = [_scalar_state(math.hypot(Z[2 * i], Z[2 * i + 1]), L)[0]
              for i, L in enumerate((g.L1, g.L2))]
        phi = [math.atan2(Z[2 * i + 1], Z[2 * i]) for i in range(2)]
        x, y = g.distal_tip_xy(*Z)
        resid = math.hypot(x - pd[0], y - pd[1])
        return CCSolution(Z, resid, np.array(th, float), np.array(phi, float), success,
                          self.constraint_values(Z, pd), method)

    def _newton(self, pd, x0, ref, w, tol: float = 1e-10, max_iter: int = 60):
        """Damped Gauss-Newton on J(Z) (no S-shape) from x0: H = 2 (G^T G + diag w), exact
        gradient 2 (G^T r + w (Z - ref)) (G: the analytic 2x4 Jacobian of eq. 5's planar tip),
        so its fixed point is J's stationary point. Returns Z, or None when that minimum is not
        strictly inside the theta_max circles or the iteration does not converge (SLSQP then)."""
        tipj, xd, yd = self.geometry.distal_tip_xy_jac, float(pd[0]), float(pd[1])
        rm2 = self.r_max ** 2
        W = np.diag(w)

        def ev(Z):
            x, y, G = tipj(Z[0], Z[1], Z[2], Z[3])
            d = Z - ref
            return (x - xd) ** 2 + (y - yd) ** 2 + float(w @ (d * d)), x - xd, y - yd, G

        Z = np.array(x0, float)
        f, ex, ey, G = ev(Z)
        for _ in range(max_iter):
            grad = G[0] * ex + G[1] * ey + w * (Z - ref)
            dz = np.linalg.solve(G.T @ G + W, -grad)
            size = np.max(np.abs(dz))
            if size < tol:
                break
            if size < 1e-6:  # quadratic region: J's rounding (~1e-17) no longer resolves
                Z = Z + dz   # such steps, so take them without the line search
                f, ex, ey, G = ev(Z)
                continue
            t = 1.0
            while True:
                Zn = Z + t * dz
                new = ev(Zn)
                if new[0] <= f or t < 1e-6:
                    break
                t *= 0.5
            if new[0] > f:
                return None
            Z, (f, ex, ey, G) = Zn, new
        else:
            return None
        if Z[0] ** 2 + Z[1] ** 2 >= rm2[0] or Z[2] ** 2 + Z[3] ** 2 >= rm2[1]:
            return None  # the unconstrained minimum lies outside: a constraint is active
        return Z

    def solve_path(self, targets, z_refs=None, warm: bool = True) -> np.ndarray:
        """Z (T, 4) for targets (T, 2) mm, each solve warm-started from the previous one."""
        targets = np.asarray(targets, float)
        out = np.empty((len(targets), 4))
        prev = None
        for t, pd in enumerate(targets):
            ref = None if z_refs is None else z_refs[t]
            sol = self.solve(pd, z0=prev if warm else None, z_ref=ref)
            if not self.satisfied(sol.Z, pd, tol=1e-5) and prev is not None:
                sol = self.solve(pd, z_ref=ref)  # a warm start that led astray: start afresh
            out[t] = sol.Z
            prev = sol.Z
        return out


__all__ = ["Geometry", "CCRedundantIK", "CCSolution", "bend_radius", "bend_angle", "cc_rotation",
           "cc_state"]
