"""Quasi-static equilibrium of a MuJoCo model: passive + actuator + gravity forces balance.

Solves r(q) = qfrc_passive + qfrc_actuator - qfrc_bias = 0 at zero velocity (springs, chamber
moments and gravity; no contacts). The chamber map (fixed tendons, linear gains) and the springs
are linear and read from MuJoCo once; each residual is then one kinematics + RNE-gravity pass of
MuJoCo, so a command costs a few MuJoCo position passes instead of the thousands of steps that
time-stepping through a 2 s settle takes.

Method, in order of cost:

1. chord Newton: the Jacobian -dr/dq is taken by finite differences of MuJoCo's own forces at
   some earlier pose and reused; its gravity part is kept so that a change of joint stiffness
   (pressure stiffening, drift) only re-inverts a small matrix;
2. every step must lower the residual in the energy norm |r|_K = sqrt(sum r_i^2 / k_i) (N m and
   N on one scale); a step of a stale chord that does not, or that contracts the residual by less
   than half, re-linearises at the current pose (a standing arm's gravity stiffness changes a lot
   with the bend, so a chord from the straight pose can diverge on a far command or on the way
   back to rest); a fresh Newton step is shortened by backtracking until the residual drops;
3. load continuation, if that fails (from a far warm start the Newton path can cross poses
   where gravity makes the potential non-convex, and |r|_K stalls at a minimum that is no
   equilibrium): the load (actuator forces and joint stiffness) is ramped from the last
   converged equilibrium (at first, the unloaded one) to the new one in adaptive sub-steps,
   each solved by 1-2: the quasi-static loading path.

The answer is an equilibrium to the same tolerance whichever stage produced it. Path
dependence: where the potential has one minimum the sub-steps change nothing but the cost.
Where it has several (a standing arm can buckle), 1-2 find the branch near the warm start and 3
the branch the previous equilibrium reaches along the load ramp, which is what a slowly loaded
real arm does. The sub-steps are numerical only: pressure effects (hysteresis, creep, delay) are
evaluated once for the commanded load before the solve and never see the intermediate loads.
"""

from __future__ import annotations

import mujoco
import numpy as np

_max = np.maximum.reduce  # ndarray.max without its Python wrapper (called per residual)


class StaticSolver:
    """Equilibrium solver for one (model, data) pair. Works in qpos == qvel space (hinges and
    slides). tol: on the generalised-force residual (N m for hinges, N for slides). max_iter:
    Newton steps per solve (per sub-step in continuation). max_substeps: finest load sub-step
    is 1/max_substeps of the load change."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, tol: float = 1e-9,
                 max_iter: int = 30, max_substeps: int = 256):
        if model.nq != model.nv:
            raise ValueError("StaticSolver needs a model whose joints are all hinges/slides")
        self.m, self.d = model, data
        self.tol = tol
        self.max_iter = max_iter
        self.max_substeps = max_substeps
        self._stiff_ref = None
        self._Hinv = None
        self._k_inv = None  # stiffness the chord inverse was taken with
        self.k_rtol = 0.02
        self._anchor = None  # last converged (q, tau, k): start of the load continuation
        self.iterations = 0  # Newton steps of the last solve (all sub-steps)
        self.linearisations = 0  # finite-difference Jacobians of the last solve
        self.substeps = 0  # load sub-steps of the last solve (0: no continuation needed)
        self._bias = np.zeros(model.nv)
        self._qpos = data.qpos  # a view on data's buffer, taken once (each access makes one)

    def _linear_parts(self) -> None:
        """Actuator map B (qfrc_actuator = B ctrl: fixed tendons, linear gains) and spring K,
        read from MuJoCo once so that an iteration only needs kinematics and gravity."""
        m, d = self.m, self.d
        ctrl = d.ctrl.copy()
        d.qpos[:] = 0.0
        d.qvel[:] = 0.0
        mujoco.mj_fwdPosition(m, d)
        mujoco.mj_fwdVelocity(m, d)
        B = np.empty((m.nv, m.nu))
        for i in range(m.nu):
            d.ctrl[:] = 0.0
            d.ctrl[i] = 1.0
            mujoco.mj_fwdActuation(m, d)
            B[:, i] = d.qfrc_actuator
        d.ctrl[:] = ctrl
        self._B = B
        self._k = m.jnt_stiffness[m.dof_jntid].copy()
        self._qspring = m.qpos_spring[m.jnt_qposadr[m.dof_jntid]].copy()

    def residual(self, q: np.ndarray, tau: np.ndarray | None = None) -> np.ndarray:
        """Generalised force imbalance (N m, N) at q, zero velocity, controls in data.ctrl
        (``tau``: the actuator forces B @ ctrl, when the caller has them)."""
        m, d = self.m, self.d
        self._qpos[:] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_rne(m, d, 0, self._bias)  # gravity only: qvel = 0, qacc ignored
        if tau is None:
            tau = self._B @ d.ctrl
        return tau - self._k * (q - self._qspring) - self._bias

    def residual_mujoco(self, q: np.ndarray) -> np.ndarray:
        """The same imbalance from MuJoCo's full forward pass (reference for tests)."""
        m, d = self.m, self.d
        d.qpos[:] = q
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        return d.qfrc_passive + d.qfrc_actuator - d.qfrc_bias

    # ------------------------------------------------------------ linearisation
    def _factor(self, q: np.ndarray, tau: np.ndarray) -> None:
        """Finite-difference Jacobian at q; keeps its gravity part G (J = -diag(k) + G)."""
        n = self.m.nv
        r0 = self.residual(q, tau)
        J = np.empty((n, n))
        eps = 1e-6
        for i in range(n):
            qq = q.copy()
            qq[i] += eps
            J[:, i] = (self.residual(qq, tau) - r0) / eps
        self._G = J + np.diag(self._k)
        self._refresh(self._k, force=True)
        self.linearisations += 1

    def _refresh(self, k: np.ndarray, force: bool = False) -> None:
        """Joint stiffness k (per dof) of the residual, and the chord inverse for it and the kept
        gravity part. The inverse is only a preconditioner: it is kept while no stiffness moved
        by more than ``k_rtol`` since it was taken (drift and stiffening move k a little on
        every solve), unless ``force``."""
        self._k = k
        if force or self._k_inv is None or np.any(np.abs(k - self._k_inv)
                                                  > self.k_rtol * np.abs(self._k_inv)):
            self._Hinv = np.linalg.inv(np.diag(k) - self._G)
            self._k_inv = k.copy()
        kp = np.where(k > 0, k, 1.0)
        self._w = 1.0 / kp  # energy-norm weights of the residual

    # ------------------------------------------------------------------ Newton
    def _newton(self, q: np.ndarray, tau: np.ndarray) -> np.ndarray | None:
        """Equilibrium for (tau, self._k) from q by chord/Newton steps with backtracking on
        |r|_K; None if no step lowers the residual or max_iter is spent. On success, data
        holds the kinematics of the returned q."""
        r = self.residual(q, tau)
        w, tol2 = self._w, self.tol * self.tol
        rr = r * r
        if _max(rr) < tol2:  # max |r_i| < tol
            return q
        nr = np.dot(rr, w)  # squared energy norm
        fresh = False  # chord linearised at the current q
        for _ in range(self.max_iter):
            self.iterations += 1
            dq = self._Hinv @ r
            a = 1.0
            while True:
                q1 = q + dq if a == 1.0 else q + a * dq
                r1 = self.residual(q1, tau)
                rr = r1 * r1
                if _max(rr) < tol2:
                    return q1  # data holds its kinematics (the last residual)
                n1 = np.dot(rr, w)
                ok = n1 <= (1.0 - 1e-4 * a) ** 2 * nr  # Armijo on |r|_K
                if ok or not fresh or a < 2.0 ** -12:
                    break
                a *= 0.5
            if not ok:
                if fresh:
                    return None  # a fresh Newton direction that no step length improves
                self._factor(q, tau)  # stale chord: re-linearise here and retry
                w = self._w
                fresh = True
                continue
            slow = n1 > 0.25 * nr  # |r|_K contracted by less than half
            q, r, nr = q1, r1, n1
            fresh = False
            if slow:
                self._factor(q, tau)
                w = self._w
                fresh = True
        return None

    def _continuation(self, tau: np.ndarray, k: np.ndarray) -> np.ndarray | None:
        """Ramp (tau, k) from the last equilibrium to the target in adaptive sub-steps."""
        if self._anchor is None:
            return None
        q, tau0, k0 = (a.copy() for a in self._anchor)
        s, ds = 0.0, 0.25
        while s < 1.0:
            s1 = min(1.0, s + ds)
            if s1 < 1.0:
                self._refresh(k0 + s1 * (k - k0))
                q1 = self._newton(q, tau0 + s1 * (tau - tau0))
            else:  # the target load exactly
                self._refresh(k)
                q1 = self._newton(q, tau)
            if q1 is None:
                ds *= 0.5
                if ds < 1.0 / self.max_substeps:
                    self._refresh(k)
                    return None
                continue
            q, s = q1, s1
            self.substeps += 1
            ds = min(2.0 * ds, 0.5)
        return q

    def solve(self, q0: np.ndarray | None = None) -> np.ndarray:
        """Equilibrium configuration for the controls in data.ctrl, warm-started at q0."""
        q = np.array(self.d.qpos if q0 is None else q0, dtype=float)
        self.iterations = self.linearisations = self.substeps = 0
        if self._stiff_ref is None:
            self._linear_parts()
            self._factor(q, self._B @ self.d.ctrl)
            self._stiff_ref = self.m.jnt_stiffness.copy()
            self._stiff_bytes = self._stiff_ref.tobytes()
        else:
            stiff = self.m.jnt_stiffness
            if stiff.tobytes() != self._stiff_bytes:  # drift, stiffening: k moved
                self._refresh(stiff[self.m.dof_jntid].copy())
                self._stiff_ref = stiff.copy()
                self._stiff_bytes = stiff.tobytes()
        k = self._k.copy()
        tau = self._B @ self.d.ctrl
        if self._anchor is None:  # the unloaded equilibrium: where continuation starts
            qa = self._newton(q.copy(), np.zeros_like(tau))
            if qa is not None:
                self._anchor = (qa, np.zeros_like(tau), k.copy())
        sol = self._newton(q, tau)
        if sol is None:
            sol = self._continuation(tau, k)
        if sol is None:
            raise RuntimeError("static equilibrium did not converge; lower the command or "
                               "check the stiffness parameters")
        self._anchor = (sol.copy(), tau, k)  # tau and k: fresh arrays, never edited in place
        # data holds the kinematics of sol (its last residual); sites are current for tip_poses
        return sol
