"""Static equilibrium of the closed-loop scissor mechanism: a Newton (SQP) solve on MuJoCo's forces.

Unknowns: the hinge angles q (all DOF but the ones held fixed, e.g. a sticking play joint) and the
closure forces lambda of the ``connect`` loops. Equations (zero velocity, no contacts):

    G_f(q) + J_f(q)^T lambda = 0      force balance of every free DOF,
    h(q) = lambda / k_c               every loop closed (the two in-plane rows of each connect)
                                      up to the stretch of a stiff pin/link spring k_c,

with G = dV/dq the gradient of the potential: gravity (MuJoCo's RNE bias at rest, ``mj_rne``),
joint springs (flex hinges of ``compliance``) and the servos' position loops kp (q - ctrl).
h and J come from the closure sites (``mj_jacSite``). Each iteration solves the KKT system
[[H, J_f^T], [J_f, 0]] [dq; lambda] = [-G_f; -h]; H, the Hessian of the Lagrangian, is taken by
finite differences of MuJoCo's forces, refreshed after every step larger than 1e-3 rad (full
Newton far from the solution) and reused otherwise (chord Newton on small command changes).

Why k_c (default 1e9 N/m: pins and links far stiffer than anything else here, gaps of
nanometres under the mechanism's loads) and not exact closures: the intermediate link C1C2 is
redundant once the platform is kept level (see spec.py), so the exact KKT matrix is singular;
the stiff pin spring splits the load among redundant closures and keeps it regular. The nominal
model reproduces the analytic kinematics to the servo droop (< 0.5 mm at the platform). The generalised force each fixed DOF
must supply (``hold``) is returned: the clearance effect compares it with the joint friction.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .spec import closure_pairs


class StaticSolver:
    """Equilibrium of one (model, data) pair; hinges only (qpos == qvel space)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, closure_stiffness: float = 1e9,
                 tol_h: float = 1e-11, tol_f: float = 1e-8, max_iter: int = 60):
        if model.nq != model.nv:
            raise ValueError("the static solver needs a model of hinges only")
        self.m, self.d = model, data
        self.tol_h, self.tol_f, self.max_iter = tol_h, tol_f, max_iter
        self.eps = 1.0 / closure_stiffness  # m/N
        self.max_step = 0.1  # rad per Newton step
        self.pairs = np.array(closure_pairs(model), dtype=int).reshape(-1, 2)
        self.rows = 2 * len(self.pairs)
        nv = model.nv
        self._k = model.jnt_stiffness[model.dof_jntid].copy()
        self._qs = model.qpos_spring[model.jnt_qposadr[model.dof_jntid]].copy()
        # servo position loops as springs toward their targets (joint transmission, gear 1)
        self._servo_dof = []
        self._servo_kp = []
        for a in range(model.nu):
            if model.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT:
                raise ValueError("only joint servos are supported")
            self._servo_dof.append(model.jnt_dofadr[model.actuator_trnid[a, 0]])
            self._servo_kp.append(model.actuator_gainprm[a, 0] * model.actuator_gear[a, 0] ** 2)
        self._servo_dof = np.array(self._servo_dof, int)
        self._servo_kp = np.array(self._servo_kp)
        self._bias = np.zeros(nv)
        self._jp1 = np.zeros((3, nv))
        self._jp2 = np.zeros((3, nv))
        self._H = None
        self._H_free = None
        self.iterations = 0
        self.lam = np.zeros(self.rows)

    def reset(self) -> None:
        """Forget the chord Hessian and multipliers (a reset env repeats its solves exactly)."""
        self._H = None
        self.lam = np.zeros(self.rows)

    def evaluate(self, q: np.ndarray, ctrl: np.ndarray):
        """(G (nv,), h (rows,), J (rows, nv)) at q: potential gradient, closure gaps, Jacobian.

        In-plane rows: world x and z, the base frame's X and Y (the base is fixed)."""
        m, d = self.m, self.d
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_rne(m, d, 0, self._bias)  # gravity only at qvel = 0
        G = self._bias + self._k * (q - self._qs)
        G[self._servo_dof] += self._servo_kp * (q[self._servo_dof] - ctrl)
        h = np.empty(self.rows)
        J = np.empty((self.rows, m.nv))
        for i, (s1, s2) in enumerate(self.pairs):
            mujoco.mj_jacSite(m, d, self._jp1, None, s1)
            mujoco.mj_jacSite(m, d, self._jp2, None, s2)
            gap = d.site_xpos[s1] - d.site_xpos[s2]
            h[2 * i], h[2 * i + 1] = gap[0], gap[2]
            J[2 * i] = self._jp1[0] - self._jp2[0]
            J[2 * i + 1] = self._jp1[2] - self._jp2[2]
        return G, h, J

    def _hessian(self, q, ctrl, lam, free):
        G0, _, J0 = self.evaluate(q, ctrl)
        r0 = G0 + J0.T @ lam
        H = np.empty((len(free), len(free)))
        eps = 1e-7
        for c, j in enumerate(free):
            qq = q.copy()
            qq[j] += eps
            G, _, J = self.evaluate(qq, ctrl)
            H[:, c] = ((G + J.T @ lam) - r0)[free] / eps
        return 0.5 * (H + H.T)

    def solve(self, q0: np.ndarray, ctrl: np.ndarray, fixed: dict[int, float] | None = None):
        """Equilibrium for servo targets ``ctrl`` (rad), warm-started at q0; see ``_solve``.
        A failed solve is retried once from q0 with a fresh Hessian and multipliers."""
        self.d.qvel[:] = 0.0  # statics: the RNE bias must be gravity alone (cvel = 0 too)
        mujoco.mj_kinematics(self.m, self.d)
        mujoco.mj_comPos(self.m, self.d)
        mujoco.mj_comVel(self.m, self.d)
        try:
            return self._solve(q0, ctrl, fixed)
        except RuntimeError:
            self._H = None
            self.lam = np.zeros(self.rows)
            return self._solve(q0, ctrl, fixed, max_iter=100)

    def _solve(self, q0, ctrl, fixed=None, max_step=None, max_iter=None):
        """Equilibrium for servo targets ``ctrl`` (rad), warm-started at q0.

        fixed: {dof: value} held (a sticking play joint). Returns (q, hold), hold the generalised
        force (N m) each fixed DOF must supply, in the order of ``fixed``'s keys. Data holds the
        kinematics of the returned q."""
        m = self.m
        q = np.array(q0, dtype=float)
        fixed = fixed or {}
        fdofs = np.array(list(fixed), dtype=int)
        if len(fdofs):
            q[fdofs] = list(fixed.values())
        free = np.setdiff1d(np.arange(m.nv), fdofs)
        key = tuple(fdofs)
        lam = self.lam
        if self._H is None or self._H_key != key:
            self._H = self._hessian(q, ctrl, lam, free)
            self._H_key = key
        nf = len(free)
        n_refresh = 0
        max_step = self.max_step if max_step is None else max_step
        for it in range(self.max_iter if max_iter is None else max_iter):
            G, h, J = self.evaluate(q, ctrl)
            Jf = J[:, free]
            rf = G[free] + Jf.T @ lam
            if np.abs(h - self.eps * lam).max() < self.tol_h and np.abs(rf).max() < self.tol_f:
                break
            A = np.zeros((nf + self.rows, nf + self.rows))
            A[:nf, :nf] = self._H
            A[:nf, nf:] = Jf.T
            A[nf:, :nf] = Jf
            A[nf:, nf:] = -self.eps * np.eye(self.rows)
            rhs = np.concatenate([-G[free], -h])
            try:
                x = np.linalg.solve(A, rhs)
            except np.linalg.LinAlgError:
                x = np.linalg.lstsq(A, rhs, rcond=None)[0]
            dq = x[:nf]
            big = np.abs(dq).max()
            if big > max_step:  # long command jumps: limit the step, keep the direction
                dq = dq * (max_step / big)
                lam = lam + (x[nf:] - lam) * (max_step / big)
            else:
                lam = x[nf:]
            q[free] += dq
            if np.abs(x[:nf]).max() > 1e-3 or it >= 4:  # far from the solution: full Newton
                self._H = self._hessian(q, ctrl, lam, free)
                n_refresh += 1
        else:
            raise RuntimeError("static equilibrium did not converge (configuration near a "
                               "singularity or a load beyond the servos)")
        self.iterations = it
        self.lam = lam
        hold = (G + J.T @ lam)[fdofs] if len(fdofs) else np.zeros(0)
        return q, hold
