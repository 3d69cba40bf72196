"""Seed 004's controller (Section 5.3): feedforward from the characterisation fits plus the
adaptive gain-scheduled PID of eqs. (17)-(20) in actuator space, and the square trajectory.

Feedforward (5.3.1): the reference (theta, phi) -> actuator angles q_ref by eq. (8)'s
two-chamber inverse -> u_ff = f(q_ref) (eq. 13, ``CharacterisationFit``).

Feedback (5.3.2): e = q_ref - q (deg; q from the measured tip orientation by the same
inverse), u_fb,i = K_p,i(q_i) e_i + K_i,i(q_i) int e_i dt + K_d,i(q_i) de_i/dt (eq. 19; the
seed's unknown inertia M is folded into the gains, so the gains are in bar/deg, bar/(deg s),
bar s/deg). Each gain is scheduled by eq. (20) on the adaptive parameter k_i(q_i) = df_i/dq_i
(eq. 17) between its values tuned at the chamber's two equilibrium points q_min (smallest k_i)
and q_max (largest k_i): K(q) = K^min + (k(q) - k(q_min)) / (k(q_max) - k(q_min))
(K^max - K^min), clipped to [K^min, K^max], and held at K^min for q_i below q_min and at
K^max above q_max: the seed interpolates between its two points (20 and 92 deg for chamber 1),
and with Table 2's S-shaped curve k_i is largest near straight (a_1 = 0.0169 bar/deg, twice its
value at 92 deg), where the seed's text wants the low gain ("lower in the straight
configuration"); scheduling on k_i there gave the high gain (quick square, default gains:
theta/phi MAE 2.74/3.62 deg against 1.98/2.08 deg held, measured). Eq. (20) as printed weighs
K^min by (k - k_min) and K^max by (k_max - k), which gives K^min at q_max, the opposite of the
seed's text and Figure 11 ("a higher gain at bent configuration", K^max = 5.4 > K^min = 2.6);
``eq20_as_printed=True`` uses the printed weights.

Tuning: the seed tuned the gains at its two points by hand on the hardware. Here the gains at a
point are loop gains times the local stiffness, K^x = lam * k_i(q_x) (lam_p (1), lam_i (1/s),
lam_d (s)): on the quasi-static plant dq/du = 1 / k_i the closed loop then has the same
dimensionless gain everywhere, which is what scheduling on k_i aims at. The defaults (lam_p
0, lam_i 14 /s, lam_d 0) come from a small grid (lam_p 0..0.4, lam_i 1..20) on a tuning path
that is not the benchmark's square (a circle: phi once round in 15 s, theta 30 +- 5 deg with a
5 s period, FiberSPA-v0 with the seed's effects and Table 2's stiffening, 20 Hz), minimising
theta + phi MAE: 1.40/2.42 deg there (lam_i 10: 1.39/2.84, lam_i 20: 1.88/2.23; a P gain
lam_p 0.1 at lam_i 14: 2.08/2.58, the P term limit-cycling against the regulator's 8-bit steps,
0.0078 bar, ~5 deg on the soft part of the S near 20 deg, and the chamber hysteresis);
lam_d = 0.01 s made the loop unstable on the former plant.
Integral: eq. (19) leaves open where the scheduled K_i acts; here the integral state is
int K_i(q) e dt (bar), the bumpless form of gain scheduling (Astrom and Wittenmark, cited by
the seed). K_i(q) int e dt multiplies the whole integrated error by the current gain, so with k_i
rising in q the command grows as the module bends, a positive feedback that chattered (mean
|du| 8 mbar per step against 0.7 mbar for fixed gains, stiffening alone, measured) and made the
schedule worse than fixed gains. Anti-windup: the integral does not grow while the command is
saturated in the error's direction; the derivative acts on the measurement (no kick on
reference steps).
"""

from __future__ import annotations

import numpy as np

from .poly import CharacterisationFit


def square_trajectory(n: int, max_bend_deg: float = 35.0, laps: int = 2) -> np.ndarray:
    """(n, 2) deg: (theta, phi) of a square in the tip-direction plane, corners at theta =
    max_bend_deg (phi = 45, 135, 225, 315 deg), traversed at constant speed ``laps`` times,
    starting at the first corner; phi in (-180, 180]."""
    if int(n) != n or n < 4 or int(laps) != laps or laps < 1 or not max_bend_deg > 0:
        raise ValueError("n >= 4, laps >= 1 and max_bend_deg > 0 are required")
    a = max_bend_deg / np.sqrt(2.0)
    corners = np.array([[a, a], [-a, a], [-a, -a], [a, -a], [a, a]])
    s = (np.arange(int(n)) / n * laps) % 1.0 * 4.0
    k = np.minimum(s.astype(int), 3)
    w = (s - k)[:, None]
    xy = corners[k] * (1 - w) + corners[k + 1] * w
    theta = np.hypot(xy[:, 0], xy[:, 1])
    phi = np.degrees(np.arctan2(xy[:, 1], xy[:, 0]))
    return np.stack([theta, phi], axis=1)


def wrap_deg(a):
    """Angles (deg) wrapped to (-180, 180]."""
    return -((-np.asarray(a, float) + 180.0) % 360.0 - 180.0)


def config_to_q(theta_deg, phi_deg) -> np.ndarray:
    """Eq. (8)'s two-chamber inverse in degrees: (..., 3) q from theta, phi (deg)."""
    from softenvs.robots.fiber_spa import kinematics

    return np.degrees(kinematics.configuration_to_actuator(np.radians(theta_deg),
                                                           np.radians(phi_deg)))


class AdaptivePID:
    """Feedforward + adaptive gain-scheduled PID in actuator space (module docstring).

    fit: a fitted CharacterisationFit. lam_p, lam_i, lam_d: loop gains (1, 1/s, s) giving the
    tuned gains at the two points; q_points: (3, 2) deg tuning points (default: the fit's
    extreme-stiffness angles over its q range); adaptive: False gives the conventional PID
    (gains fixed at their q_min values); feedforward / feedback switch the two parts;
    u_min, u_max: command range (bar); dt: control period (s).
    """

    def __init__(self, fit: CharacterisationFit, lam_p: float = 0.0, lam_i: float = 14.0,
                 lam_d: float = 0.0, q_points=None, adaptive: bool = True,
                 feedforward: bool = True, feedback: bool = True, eq20_as_printed: bool = False,
                 u_min: float = 0.0, u_max: float = 0.4, dt: float = 0.05):
        if not fit.is_fitted():
            raise ValueError("the characterisation fit is not fitted")
        if min(lam_p, lam_i, lam_d) < 0 or not dt > 0 or not u_max > u_min:
            raise ValueError("gains must be >= 0, dt > 0 and u_max > u_min")
        self.fit = fit
        self.lam = np.array([lam_p, lam_i, lam_d], float)
        qp = fit.extreme_stiffness_angles() if q_points is None else np.asarray(q_points, float)
        if qp.shape != (3, 2):
            raise ValueError(f"q_points must be (3, 2) deg (q_min, q_max per chamber), got "
                             f"{qp.shape}")
        self.q_points = qp
        self.k_points = np.stack([fit.stiffness(np.stack([qp[:, j]] * 3, -1)).diagonal()
                                  for j in (0, 1)], axis=1)  # (3, 2) bar/deg
        # tuned gains at the two points: (3 terms, 3 chambers, 2 points)
        self.K_points = self.lam[:, None, None] * self.k_points[None]
        self.adaptive, self.feedforward, self.feedback = bool(adaptive), bool(feedforward), \
            bool(feedback)
        self.eq20_as_printed = bool(eq20_as_printed)
        self.u_min, self.u_max, self.dt = float(u_min), float(u_max), float(dt)
        self.reset()

    def reset(self) -> None:
        self.integral = np.zeros(3)
        self._q_prev = None
        self.last = {}

    def gains(self, q_deg) -> np.ndarray:
        """(3 terms P, I, D, 3 chambers) scheduled gains at actuator angles q (deg), eq. (20)."""
        q = np.asarray(q_deg, float)
        kmin, kmax = self.k_points[:, 0], self.k_points[:, 1]
        Kmin, Kmax = self.K_points[..., 0], self.K_points[..., 1]
        if not self.adaptive:
            return Kmin.copy()
        k = self.fit.stiffness(q)
        span = np.where(np.abs(kmax - kmin) > 1e-15, kmax - kmin, 1.0)
        w = np.clip((k - kmin) / span, 0.0, 1.0)  # 0 at q_min, 1 at q_max
        # eq. (20) interpolates between its two points: outside [q_min, q_max] the nearer
        # point's gain holds (Table 2's k is largest near straight, where the seed wants the
        # low gain)
        qmin_, qmax_ = self.q_points[:, 0], self.q_points[:, 1]
        w = np.where(q <= qmin_, 0.0, np.where(q >= qmax_, 1.0, w))
        if self.eq20_as_printed:
            return w * Kmin + (1 - w) * Kmax
        return (1 - w) * Kmin + w * Kmax

    def command(self, ref_deg, meas_deg) -> np.ndarray:
        """Pressures (3,) bar for the reference and the measured (theta, phi) (deg)."""
        ref = np.asarray(ref_deg, float)
        meas = np.asarray(meas_deg, float)
        if ref.shape != (2,) or meas.shape != (2,) or not (np.all(np.isfinite(ref))
                                                         and np.all(np.isfinite(meas))):
            raise ValueError("reference and measurement must be finite (theta, phi) in deg")
        q_ref = config_to_q(*ref)
        q = config_to_q(max(meas[0], 0.0), meas[1])
        u_ff = self.fit.predict(q_ref) if self.feedforward else np.zeros(3)
        u = u_ff.copy()
        if self.feedback:
            e = q_ref - q
            K = self.gains(q)
            dq = np.zeros(3) if self._q_prev is None else (q - self._q_prev) / self.dt
            self._q_prev = q
            # the integral term accumulates K_i(q) e dt (bar), so a change of the scheduled
            # gain does not rescale what was integrated before (module docstring)
            trial = self.integral + K[1] * e * self.dt
            u_try = u_ff + K[0] * e + trial - K[2] * dq
            # conditional integration (anti-windup)
            sat_hi, sat_lo = u_try > self.u_max, u_try < self.u_min
            grow = ~((sat_hi & (e > 0)) | (sat_lo & (e < 0)))
            self.integral = np.where(grow, trial, self.integral)
            u = u_ff + K[0] * e + self.integral - K[2] * dq
            self.last = {"e": e, "K": K, "q": q, "q_ref": q_ref}
        return np.clip(u, self.u_min, self.u_max)


def track(env, controller: AdaptivePID, ref_deg: np.ndarray, settle_steps: int = 0,
          seed: int = 0) -> dict:
    """Run ``controller`` on ``env`` (FiberSPA-v0, one control period per step) along
    ``ref_deg`` (n, 2) (theta, phi) deg, after ``settle_steps`` steps at the first reference
    (not scored). Returns {"ref", "meas" (n, 2) deg, "u" (n, 3) bar, "theta_mae", "phi_mae"}."""
    ref = np.asarray(ref_deg, float)
    if ref.ndim != 2 or ref.shape[1] != 2 or len(ref) < 1:
        raise ValueError(f"reference must be (n, 2) (theta, phi) deg, got {ref.shape}")
    env.reset(seed=seed)
    controller.reset()
    meas = np.zeros(2)
    seq = [ref[0]] * int(settle_steps) + list(ref)
    M, U = [], []
    for r in seq:
        u = controller.command(r, meas)
        _, _, _, _, info = env.step(u.astype(np.float32))
        meas = np.array([info["theta_deg"], info["phi_deg"]])
        M.append(meas)
        U.append(u)
    M = np.array(M)[int(settle_steps):]
    U = np.array(U)[int(settle_steps):]
    return {"ref": ref, "meas": M, "u": U,
            "theta_mae": float(np.mean(np.abs(M[:, 0] - ref[:, 0]))),
            "phi_mae": float(np.mean(np.abs(wrap_deg(M[:, 1] - ref[:, 1]))))}


__all__ = ["AdaptivePID", "square_trajectory", "track", "wrap_deg", "config_to_q"]
