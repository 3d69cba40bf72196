"""Seed 001's control loop (Section 3.3, Figure 9) on PaulSegment-v0, and its open-loop baseline.

Closed loop: the Reference Generator turns the target x_ref (mm) into reference inflation times
t_ref (ms); every iteration the State Estimator turns the measured cord voltages u_mes (V) into
the estimated inflation times t_est (ms), and a P controller sends the signed valve times
u = clip(kp (t_ref - t_est), -max_step_ms, max_step_ms) (> 0 inlet, < 0 exhaust; the seed caps
one iteration at 300 ms, Section 4.1). It stops when every |t_ref - t_est| < tol_ms or after
n_iter iterations. The seed uses P only ("virtually zero overshoot ... make the use of integral
or derivative actions unnecessary"); kp = 1 sends the whole estimated error in time.

Open loop (no sensors): with an intermediate deflation the segment is deflated fully and t_ref is
sent as inflation times, exactly the training protocol; without one, the change of reference
t_ref - t_ref,prev is sent (inlet for increases, exhaust for decreases), the only open-loop move
possible when the state is not measured.

Both run on an env whose step is quasi-static (``PaulSegmentEnv(step_mode="quasistatic")``):
each command is followed by the settle time, then the voltages and the tip are read.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .nets import T_MAX_MS, ReferenceGenerator, StateEstimator


@dataclass
class ReachResult:
    """One target: the tip reached (mm, noise-free), its error (mm), the commands sent (ms),
    the estimated inflation times after each iteration (ms) and the reference times (ms)."""

    target_mm: np.ndarray
    tip_mm: np.ndarray
    error_mm: float
    t_ref_ms: np.ndarray
    commands_ms: list = field(default_factory=list)
    t_est_ms: list = field(default_factory=list)


def _check_target(x):
    x = np.asarray(x, float)
    if x.shape != (3,) or not np.all(np.isfinite(x)):
        raise ValueError(f"target must be a finite (3,) position in mm, got {x!r}")
    return x


class PaulController:
    """Seed 001's controller: Reference Generator + State Estimator + P on inflation times.

    kp (1): proportional gain (ms of valve time per ms of inflation-time error); max_step_ms
    (300): cap on one iteration's valve time; n_iter (15): iterations per target; tol_ms (15):
    stop when every error is below it (the seed's data grid is 50 ms)."""

    def __init__(self, reference: ReferenceGenerator, estimator: StateEstimator | None = None,
                 kp: float = 1.0, max_step_ms: float = 300.0, n_iter: int = 15,
                 tol_ms: float = 15.0):
        if not reference.is_fitted():
            raise ValueError("the reference generator is not fitted")
        if estimator is not None and not estimator.is_fitted():
            raise ValueError("the state estimator is not fitted")
        if not kp > 0 or not 0 < max_step_ms <= T_MAX_MS or int(n_iter) != n_iter or n_iter < 1:
            raise ValueError("kp > 0, 0 < max_step_ms <= 1000 and n_iter >= 1 are required")
        self.reference, self.estimator = reference, estimator
        self.kp, self.max_step_ms, self.n_iter, self.tol_ms = (float(kp), float(max_step_ms),
                                                               int(n_iter), float(tol_ms))
        self._t_prev = np.zeros(3)
        self._volts = None

    # the env is a PaulSegmentEnv (or its TimeLimit wrapper)
    @staticmethod
    def _step(env, u):
        u = np.clip(np.asarray(u, float), -T_MAX_MS, T_MAX_MS).astype(np.float32)
        obs, _, _, _, info = env.step(u)
        return obs, info

    def reset(self, env, seed: int = 0):
        """Reset the env (rest, vented) and the controller's memory."""
        obs, info = env.reset(seed=seed)
        self._t_prev = np.zeros(3)
        self._volts = obs[:3].copy()
        return obs, info

    def reach(self, env, target_mm, deflate: bool, closed_loop: bool) -> ReachResult:
        """Move the tip to ``target_mm`` (mm, base frame); returns a ReachResult."""
        x = _check_target(target_mm)
        if closed_loop and self.estimator is None:
            raise ValueError("closed loop needs a state estimator")
        if self._volts is None:
            raise ValueError("call reset(env) first")
        t_ref = self.reference.times(x)
        res = ReachResult(x, np.zeros(3), np.nan, t_ref)
        info = None
        if deflate:
            obs, info = self._step(env, np.full(3, -T_MAX_MS))
            self._volts = obs[:3].copy()
            self._t_prev = np.zeros(3)
        if not closed_loop:
            u = t_ref - self._t_prev
            obs, info = self._step(env, u)
            res.commands_ms.append(u)
            self._volts = obs[:3].copy()
        else:
            for _ in range(self.n_iter):
                t_est = self.estimator.predict(self._volts)
                res.t_est_ms.append(t_est)
                e = t_ref - t_est
                if np.all(np.abs(e) < self.tol_ms):
                    break
                u = np.clip(self.kp * e, -self.max_step_ms, self.max_step_ms)
                obs, info = self._step(env, u)
                res.commands_ms.append(u)
                self._volts = obs[:3].copy()
        self._t_prev = t_ref
        if info is None:  # nothing sent: read the current tip
            info = {"tip_true_m": env.unwrapped.sim.tip_poses()[0][0]}
        res.tip_mm = np.asarray(info["tip_true_m"], float) * 1e3
        res.error_mm = float(np.linalg.norm(res.tip_mm - x))
        return res


def reachable_targets(n: int, seed: int, effects=None) -> np.ndarray:
    """(n, 3) mm: tips of the simulated segment (with ``effects``) for uniform random inflation
    times in [0, 1000] ms from empty (off the training grid), noise-free."""
    from softenvs.envs.base import parse_effects
    from softenvs.robots.paul_segment.sim import PaulSimulator
    from softenvs.robots.paul_segment.spec import RobotSpec

    if int(n) != n or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    robot = RobotSpec()
    sim = PaulSimulator(robot, parse_effects(effects, robot))
    rng = np.random.default_rng(seed)
    out = []
    for t in rng.uniform(0.0, T_MAX_MS, (int(n), 3)):
        sim.reset()
        sim.command(t)
        sim.settle(2.0)
        out.append(sim.tip_poses()[0][0] * 1e3)
    return np.array(out)


__all__ = ["PaulController", "ReachResult", "reachable_targets"]
