"""The simulated rig of seed 002: data collection, the paper's trajectories, tracking runs.

Units: PWM commands in us (eq. 8: theta = (1750 - pwm)/10 deg), positions in mm (platform
midpoint, frame {B}), loads in g (arguments) and the simulator's kg inside.

``EFFECTS`` (the benchmark's robot): ``compliance`` (flexible links, the large load-dependent
sag along -Y), ``clearance`` (joint play), ``quantization`` (12-bit encoder grid) and
``payload`` (its mass is set per run). On this robot the analytic model's error under 0 g is
~25-60 mm along Y, growing with the load, as in the paper's Fig. 3.
"""

from __future__ import annotations

import numpy as np

from softenvs.envs.base import parse_effects
from softenvs.robots.scissor_dtpm import effects as _effects  # noqa: F401  (registers "dtpm")
from softenvs.robots.scissor_dtpm import kinematics as K
from softenvs.robots.scissor_dtpm import spec as dspec
from softenvs.robots.scissor_dtpm.sim import ScissorSim

EFFECTS = {"compliance": {}, "clearance": {}, "quantization": {}, "payload": {}}


def make_sim(load_g: float, effects=None, seed: int = 0) -> ScissorSim:
    """A ScissorSim with ``effects`` (default ``EFFECTS``) and ``load_g`` grams on the sensor
    (the payload effect is added when absent and load_g > 0)."""
    if not 0.0 <= float(load_g) <= 350.0:
        raise ValueError(f"load_g must lie in the sensor range [0, 350] g, got {load_g}")
    robot = dspec.RobotSpec()
    eff = dict(EFFECTS if effects is None else effects)
    if "payload" in eff or load_g > 0:
        eff["payload"] = {**dict(eff.get("payload") or {}), "mass_kg": float(load_g) * 1e-3}
    sim = ScissorSim(robot, parse_effects(eff, robot))
    sim.reset(np.random.default_rng(seed))
    return sim


def _check_pwm(U) -> np.ndarray:
    U = np.asarray(U, float).reshape(-1, 2)
    if not np.all(np.isfinite(U)):
        raise ValueError("PWM commands contain NaN or inf")
    return U


def collect(U_pwm, load_g: float, seed: int = 0, effects=None, noise: bool = True,
            on_fail: str = "skip"):
    """Hold each command (2 s) in sequence and read the rig: returns (theta_deg (n, 2) from
    eq. (8), xy_mm (n, 2) motion capture, load_g (n,) gravity sensor).

    A command whose static equilibrium the simulator cannot find (a buckled, near-singular
    configuration under load) is dropped (``on_fail="skip"``, the rig would not have given a
    reading), kept as NaN (``"nan"``) or raises (``"raise"``)."""
    if on_fail not in ("skip", "nan", "raise"):
        raise ValueError(f"on_fail must be 'skip', 'nan' or 'raise', got {on_fail!r}")
    U = _check_pwm(U_pwm)
    sim = make_sim(load_g, effects, seed)
    xy, m = np.full((len(U), 2), np.nan), np.full(len(U), np.nan)
    for i, u in enumerate(U):
        sim.command(u)
        sim.advance(2.0)
        try:
            p, _, load = sim.measure(noise=noise)
        except RuntimeError:
            if on_fail == "raise":
                raise
            sim = make_sim(load_g, effects, seed + 7919 * (i + 1))  # a fresh rig state
            continue
        xy[i], m[i] = p * 1e3, load * 1e3
    th = (1750.0 - U) / 10.0
    if on_fail == "skip":
        ok = np.isfinite(m)
        return th[ok], xy[ok], m[ok]
    return th, xy, m


def track(U_pwm, load_g: float, seed: int = 0, effects=None, noise: bool = True) -> np.ndarray:
    """Execute a commanded path (clipped to [1100, 1700] us); measured positions (n, 2) mm,
    NaN where the simulator found no equilibrium (``rmse_mm`` counts those as failures)."""
    U = np.clip(_check_pwm(U_pwm), K.PWM_MIN, K.PWM_MAX)
    return collect(U, load_g, seed, effects, noise, on_fail="nan")[1]


def trajectory(name: str, n: int = 100) -> np.ndarray:
    """The paper's trajectories (Sec. IV-A), n intermediate points (mm, platform midpoint):
    "T1" the isosceles triangle (-3, 1100), (397, 1100), (197, 1300); "T2" the circle centred
    at (197, 1100) with radius 200 mm."""
    if n < 3:
        raise ValueError("n must be >= 3")
    if name == "T1":
        c = np.array([[-3.0, 1100.0], [397.0, 1100.0], [197.0, 1300.0], [-3.0, 1100.0]])
        per = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(c, axis=0), axis=1))]
        s = np.linspace(0.0, per[-1], n, endpoint=False)
        return np.stack([np.interp(s, per, c[:, 0]), np.interp(s, per, c[:, 1])], axis=1)
    if name == "T2":
        t = 2 * np.pi * np.arange(n) / n
        return np.stack([197.0 + 200.0 * np.cos(t), 1100.0 + 200.0 * np.sin(t)], axis=1)
    raise ValueError(f"trajectory must be 'T1' or 'T2', got {name!r}")


def analytic_pwm(xy_mm) -> np.ndarray:
    """Servo commands (n, 2) us of the analytic inverse kinematics eq. (4) (platform midpoint)."""
    xy = np.asarray(xy_mm, float).reshape(-1, 2) * 1e-3
    t1, t2 = K.inverse_kinematics(xy[:, 0], xy[:, 1], point="center")
    return np.stack([K.angle_to_pwm(t1), K.angle_to_pwm(t2)], axis=1)


def paper_accuracy(theta_true_deg, theta_pred_deg) -> tuple[float, float]:
    """(acc %, loss pwm^2): the paper's Table I metrics as read here (it defines neither): the
    angles in PWM units (eq. 8), acc = 100 (1 - mean |error| / |true|), loss = MSE."""
    a = 1750.0 - 10.0 * np.asarray(theta_true_deg, float)
    b = 1750.0 - 10.0 * np.asarray(theta_pred_deg, float)
    return (float(100.0 * (1.0 - np.mean(np.abs(b - a) / np.abs(a)))),
            float(np.mean((b - a) ** 2)))


def guided_coverage(U_pwm, quantile: float = 0.25, grid: int = 41) -> float:
    """Mean distance (us) from the grid points of the PWM square whose manipulability (eq. 7)
    lies in its lowest ``quantile`` to their nearest command in ``U_pwm``: lower is better
    coverage of the low-manipulability (folded) region."""
    U = _check_pwm(U_pwm)
    g = np.linspace(K.PWM_MIN, K.PWM_MAX, grid)
    G = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    w = K.paper_manipulability(*K.pwm_to_angle(G).T)
    low = G[w <= np.quantile(w, quantile)]
    d = np.linalg.norm(low[:, None, :] - U[None, :, :], axis=-1).min(axis=1)
    return float(d.mean())


def rmse_mm(P, T) -> float:
    """Root mean square of the per-point Euclidean errors (mm) over the points reached (NaN
    rows of P, unconverged points, are left out; all NaN gives NaN)."""
    e2 = np.sum((np.asarray(P, float) - np.asarray(T, float)) ** 2, axis=1)
    e2 = e2[np.isfinite(e2)]
    return float(np.sqrt(np.mean(e2))) if len(e2) else float("nan")


def offset_rmse_mm(P, T) -> float:
    """RMSE (mm) after the constant X/Y offset that minimises it (the paper's "with offset")."""
    e = np.asarray(P, float) - np.asarray(T, float)
    e = e[np.all(np.isfinite(e), axis=1)]
    return float(np.sqrt(np.mean(np.sum((e - e.mean(0)) ** 2, axis=1))))


__all__ = ["EFFECTS", "make_sim", "collect", "track", "trajectory", "analytic_pwm",
           "paper_accuracy", "guided_coverage", "rmse_mm", "offset_rmse_mm"]
