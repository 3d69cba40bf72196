"""Quasi-static equilibrium of a MuJoCo model: passive + actuator + gravity forces balance.

Solves r(q) = qfrc_passive + qfrc_actuator - qfrc_bias = 0 at zero velocity (springs, chamber
moments and gravity; no contacts) with a chord Newton method: the Jacobian -dr/dq is taken by
finite differences of MuJoCo's own forces once; its gravity part is kept so that a change of joint
stiffness (pressure stiffening, drift) only re-inverts a small matrix, and it is refreshed when
convergence slows. The chamber
map (fixed tendons, linear gains) and the springs are linear and read from MuJoCo once; each
iteration is then one kinematics + RNE-gravity pass of MuJoCo on the warm-started configuration, so a command costs a few MuJoCo position passes instead of the
thousands of steps that time-stepping through a 2 s settle takes.
"""

from __future__ import annotations

import mujoco
import numpy as np


class StaticSolver:
    """Equilibrium solver for one (model, data) pair. Works in qpos == qvel space (hinges only)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, tol: float = 1e-9,
                 max_iter: int = 30):
        if model.nq != model.nv:
            raise ValueError("StaticSolver needs a model whose joints are all hinges/slides")
        self.m, self.d = model, data
        self.tol = tol  # on the generalised-force residual, N m
        self.max_iter = max_iter
        self._stiff_ref = None
        self._lu = None
        self.iterations = 0
        self._bias = np.zeros(model.nv)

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
        """Generalised force imbalance (N m) at q, zero velocity, controls in data.ctrl
        (``tau``: the actuator forces B @ ctrl, when the caller has them)."""
        m, d = self.m, self.d
        d.qpos[:] = q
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

    def _factor(self, q: np.ndarray) -> None:
        n = self.m.nv
        r0 = self.residual(q)
        J = np.empty((n, n))
        eps = 1e-6
        for i in range(n):
            qq = q.copy()
            qq[i] += eps
            J[:, i] = (self.residual(qq) - r0) / eps
        # J = -diag(K) + G: keep the gravity part G so a stiffness change only re-inverts
        self._G = J + np.diag(self.m.jnt_stiffness[self.m.dof_jntid])
        self._refresh()

    def _refresh(self) -> None:
        k = self.m.jnt_stiffness[self.m.dof_jntid]
        self._k = k
        self._Hinv = np.linalg.inv(np.diag(k) - self._G)
        self._stiff_ref = self.m.jnt_stiffness.copy()

    def solve(self, q0: np.ndarray | None = None) -> np.ndarray:
        """Equilibrium configuration for the controls in data.ctrl, warm-started at q0."""
        q = np.array(self.d.qpos if q0 is None else q0, dtype=float)
        if self._stiff_ref is None:
            self._linear_parts()
            self._factor(q)
        elif not np.array_equal(self._stiff_ref, self.m.jnt_stiffness):
            self._refresh()
        tau = self._B @ self.d.ctrl
        for it in range(self.max_iter):
            r = self.residual(q, tau)
            if abs(r).max() < self.tol:
                break
            q = q + self._Hinv @ r
            if it == 10:  # far from the reference: refresh the chord
                self._factor(q)
        else:
            raise RuntimeError("static equilibrium did not converge; lower the command or "
                               "check the stiffness parameters")
        self.iterations = it
        # data holds the kinematics of q (last residual); sites are current for tip_poses
        return q
