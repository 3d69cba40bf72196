"""Static equilibrium of the closed-loop scissor mechanism: a Newton (SQP) solve on MuJoCo's forces.

Unknowns: the hinge angles q (all DOF but the ones held fixed, e.g. a sticking play joint) and the
closure forces lambda of the ``connect`` loops. Equations (zero velocity, no contacts):

    G_f(q) + J_f(q)^T lambda = 0      force balance of every free DOF,
    h(q) = lambda / k_c               every loop closed (the two in-plane rows of each connect)
                                      up to the stretch of a stiff pin/link spring k_c,

with G = dV/dq the gradient of the potential: gravity (MuJoCo's RNE bias at rest, ``mj_rne``),
joint springs (flex hinges of ``compliance``) and the servos' position loops kp (q - ctrl).
h and J come from the closure sites (point Jacobians from MuJoCo's dof axes ``cdof``). Each
iteration solves the KKT system [[H, J_f^T], [J_f, -1/k_c]] [dq; dlambda] = -[r_f; h - lambda/k_c]
on the exact residuals; H, the Hessian of the Lagrangian, is taken by finite differences of
MuJoCo's forces. The factorised KKT matrix is a chord, reused across iterations and commands: J is
refreshed when a step cuts the scaled residual by less than half, H too when a step with a fresh
J does.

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
import scipy.linalg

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
        self.contraction = 0.5  # chord steps must cut the scaled residual at least this much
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
        # closure sites (s1 of every pair, then s2), the pair's x row, sign, tree root, and which
        # dofs move each site (anc[j, s]: dof j's body is an ancestor of, or is, the site's body)
        self._sites = np.r_[self.pairs[:, 0], self.pairs[:, 1]].astype(int)
        self._row_x = np.tile(2 * np.arange(len(self.pairs)), 2)
        self._sign = np.r_[np.ones(len(self.pairs)), -np.ones(len(self.pairs))]
        self._site_root = model.body_rootid[model.site_bodyid[self._sites]]
        self._anc = np.zeros((nv, len(self._sites)))
        self._S = np.zeros((6, len(self._sites)))
        for c, s in enumerate(self._sites):
            b = model.site_bodyid[s]
            while b > 0:
                for j in range(model.body_dofadr[b], model.body_dofadr[b] + model.body_dofnum[b]):
                    self._anc[j, c] = 1.0
                b = model.body_parentid[b]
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
        n = len(self.pairs)
        gap = d.site_xpos[self.pairs[:, 0]] - d.site_xpos[self.pairs[:, 1]]
        h = gap[:, [0, 2]].reshape(-1)
        # x and z rows of every site's point Jacobian from the dofs' motion axes (see
        # grad_lagrangian): v + w x (p - c)
        P = d.site_xpos[self._sites] - d.subtree_com[self._site_root]
        w, v = d.cdof[:, :3], d.cdof[:, 3:]
        jx = self._anc * (v[:, 0:1] + np.outer(w[:, 1], P[:, 2]) - np.outer(w[:, 2], P[:, 1]))
        jz = self._anc * (v[:, 2:3] + np.outer(w[:, 0], P[:, 1]) - np.outer(w[:, 1], P[:, 0]))
        J = np.empty((self.rows, m.nv))
        J[0::2] = (jx[:, :n] - jx[:, n:]).T
        J[1::2] = (jz[:, :n] - jz[:, n:]).T
        return G, h, J

    def grad_lagrangian(self, q: np.ndarray, ctrl: np.ndarray, lam: np.ndarray) -> np.ndarray:
        """G + J^T lambda at q (what ``evaluate`` gives), with the closure forces applied at the
        sites by ``mj_applyFT`` instead of building J: the cheap function the Hessian needs."""
        m, d = self.m, self.d
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_rne(m, d, 0, self._bias)
        G = self._bias + self._k * (q - self._qs)
        G[self._servo_dof] += self._servo_kp * (q[self._servo_dof] - ctrl)
        # sum over closure sites of jac_s^T f_s, f = +-(lam_x, 0, lam_z): with the dofs' motion
        # axes cdof = (w, v) about their tree's subtree_com c, jac_s[:, j] = anc[j, s] (v_j +
        # w_j x (p_s - c)), so jac_s^T f = anc * (v . f + w . ((p_s - c) x f))
        fx = self._sign * lam[self._row_x]
        fz = self._sign * lam[self._row_x + 1]
        P = d.site_xpos[self._sites] - d.subtree_com[self._site_root]
        S = self._S  # rows: (p - c) x f (f_y = 0), then f
        S[0] = P[:, 1] * fz
        S[1] = P[:, 2] * fx - P[:, 0] * fz
        S[2] = -P[:, 1] * fx
        S[3] = fx
        S[5] = fz
        return G + (self._anc * (d.cdof @ S)).sum(axis=1)

    def _hessian(self, q, ctrl, lam, free):
        r0 = self.grad_lagrangian(q, ctrl, lam)
        H = np.empty((len(free), len(free)))
        eps = 1e-7
        qq = q.copy()
        for c, j in enumerate(free):
            qq[j] = q[j] + eps
            H[:, c] = (self.grad_lagrangian(qq, ctrl, lam) - r0)[free] / eps
            qq[j] = q[j]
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
        prev = np.inf  # scaled residual before the last step
        kkt = None  # factorised KKT matrix (H and J of some earlier iterate: a chord)
        j_fresh = -2  # iterate whose J the factorisation holds
        pairs = self.pairs
        for it in range(self.max_iter if max_iter is None else max_iter):
            r = self.grad_lagrangian(q, ctrl, lam)  # G + J^T lam, and the kinematics of q
            gap = self.d.site_xpos[pairs[:, 0]] - self.d.site_xpos[pairs[:, 1]]
            ch = gap[:, [0, 2]].reshape(-1) - self.eps * lam  # closure residual h - lam / k_c
            rf = r[free]
            eh, ef = np.abs(ch).max(), np.abs(rf).max()
            if eh < self.tol_h and ef < self.tol_f:
                break
            res = max(eh / self.tol_h, ef / self.tol_f)
            if kkt is None or res > self.contraction * prev:  # the chord stalls: re-linearise
                # J first (one evaluation); the Hessian too where a step of a fresh J stalled
                if self._H is None or j_fresh == it - 1:
                    self._H = self._hessian(q, ctrl, lam, free)
                    n_refresh += 1
                j_fresh = it
                _, _, J = self.evaluate(q, ctrl)
                A = np.zeros((nf + self.rows, nf + self.rows))
                A[:nf, :nf] = self._H
                A[:nf, nf:] = J[:, free].T
                A[nf:, :nf] = J[:, free]
                A[nf:, nf:] = -self.eps * np.eye(self.rows)
                kkt = scipy.linalg.lu_factor(A, check_finite=False)
                if not np.all(np.isfinite(kkt[0])) or np.min(np.abs(np.diag(kkt[0]))) == 0.0:
                    kkt = None
            prev = res
            rhs = -np.concatenate([rf, ch])
            x = scipy.linalg.lu_solve(kkt, rhs, check_finite=False) if kkt is not None \
                else np.linalg.lstsq(A, rhs, rcond=None)[0]
            dq, dlam = x[:nf], x[nf:]
            big = np.abs(dq).max()
            if big > max_step:  # long command jumps: limit the step, keep the direction
                dq, dlam = dq * (max_step / big), dlam * (max_step / big)
            lam = lam + dlam
            q[free] += dq
        else:
            raise RuntimeError("static equilibrium did not converge (configuration near a "
                               "singularity or a load beyond the servos)")
        self.iterations = it
        self.lam = lam
        hold = r[fdofs] if len(fdofs) else np.zeros(0)
        return q, hold
