"""Quasi-static equilibrium of a MuJoCo model: passive + actuator + gravity forces balance.

Solves r(q) = qfrc_passive + qfrc_actuator - qfrc_bias = 0 at zero velocity (springs, chamber
moments and gravity; no contacts). The chamber map (fixed tendons, linear gains) and the springs
are linear and read from MuJoCo once; each residual is then one kinematics + RNE-gravity pass of
MuJoCo, so a command costs a few MuJoCo position passes instead of the thousands of steps that
time-stepping through a 2 s settle takes.

Method, in order of cost:

1. Broyden steps on LU factors of the Jacobian -dr/dq = diag(k) - G(q): G, the gravity
   stiffness, comes in closed form from the kinematics a residual already computed (joint axes,
   anchors, subtree centres of mass; ``_gravity_stiffness``), a few small matrix products
   instead of nv finite-difference residuals, so every solve starts from the exact Jacobian at
   its warm start; each accepted full step updates the factors' inverse by rank one (Kelley's
   form of Broyden's method), so the later steps converge superlinearly without new factors;
2. every step must lower the residual in the energy norm |r|_K = sqrt(sum r_i^2 / k_i) (N m and
   N on one scale); a Broyden step that does not, or that contracts |r|_K by less than
   CHORD_RATE, re-linearises (at the old pose, or at the new one); an exact Newton step is
   shortened by backtracking until the residual drops (it is a descent direction of |r|_K);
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
from scipy.linalg import lapack

#: a Broyden step must contract |r|_K at least this much, or the solve re-linearises
CHORD_RATE = 0.1
#: a solve starts on the last LU factors (no new linearisation) while no joint stiffness moved
#: by more than K_RTOL (a fraction: drift, stiffening) and no coordinate by more than Q_NEAR
#: (rad, m) since they were taken; else on fresh ones at its warm start
K_RTOL = 0.02
Q_NEAR = 0.02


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
        self._B = None  # actuator map, read on the first solve
        self._anchor = None  # last converged (q, tau, k): start of the load continuation
        self._lu = None  # the last LU factors of diag(k) - G, with their k and pose
        #: start a solve warm-started at the last answer on the last LU factors when its pose
        #: and stiffness are near theirs (K_RTOL, Q_NEAR). Off by default: the answer (within
        #: tol) then depends on what was solved before, and results must be reproducible bit
        #: for bit whatever ran earlier in the process (diagnoses in a pool or alone)
        self.reuse_factors = False
        self._sol = None  # the last solve's answer and MuJoCo's bias force there
        self._sol_bias = None
        self.iterations = 0  # Newton/Broyden steps of the last solve (all sub-steps)
        self.linearisations = 0  # gravity stiffnesses G taken in the last solve
        self.substeps = 0  # load sub-steps of the last solve (0: no continuation needed)
        self._bias = np.zeros(model.nv)
        # views into MuJoCo's arrays (they alias model/data memory), read on every iteration
        self._qpos, self._jnt_stiffness = data.qpos, model.jnt_stiffness
        self._xaxis, self._xanchor, self._subtree_com = data.xaxis, data.xanchor, data.subtree_com
        self._tree()

    def _tree(self) -> None:
        """Constants of the closed-form gravity stiffness: per dof its joint, body, subtree mass
        and type, the ancestor relation of the dof tree, and gravity (m/s^2)."""
        m = self.m
        n = m.nv
        self._jnt = m.dof_jntid.copy()
        self._jnt_all = bool(np.array_equal(self._jnt, np.arange(m.njnt)))  # one dof per joint
        self._dbody = m.dof_bodyid.copy()
        hinge = m.jnt_type[self._jnt] == mujoco.mjtJoint.mjJNT_HINGE
        self._all_hinge = bool(hinge.all())
        self._hinge = hinge.astype(float)
        anc = np.zeros((n, n), bool)  # anc[j, i]: dof i is dof j or one of its ancestors
        for j in range(n):
            i = j
            while i >= 0:
                anc[j, i] = True
                i = m.dof_parentid[i]
        self._anc = anc.astype(float)
        self._desc = (anc.T & ~np.eye(n, dtype=bool)).astype(float)  # strict descendants
        self._opt, self._subtreemass = m.opt, m.body_subtreemass  # read per linearisation

    def _linear_parts(self) -> None:
        """Actuator map B (qfrc_actuator = B ctrl: fixed tendons, linear gains) and spring
        rest positions, read from MuJoCo once so that an iteration only needs kinematics and
        gravity."""
        m, d = self.m, self.d
        ctrl = d.ctrl.copy()
        qpos, qvel = d.qpos.copy(), d.qvel.copy()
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
        d.qpos[:], d.qvel[:] = qpos, qvel
        self._B = B
        self._qspring = m.qpos_spring[m.jnt_qposadr[self._jnt]].copy()
        self._stiffness()

    def _stiffness(self) -> None:
        """Joint stiffness k per dof (N m/rad, N/m) from the model now (drift and stiffening
        edit it per solve)."""
        ks = self._jnt_stiffness
        self._set_k(ks.copy() if self._jnt_all else ks[self._jnt])

    def _set_k(self, k: np.ndarray) -> None:
        """Stiffness k of the residual, its energy-norm weights 1/k (1 where k <= 0) and the
        bounds that decide max|r| < tol from |r|_K^2 alone where they can."""
        self._k = k
        t2 = self.tol * self.tol
        kmin = k.min()
        if kmin > 0:
            self._w = 1.0 / k
            w_min, w_max = 1.0 / k.max(), 1.0 / kmin
        else:
            self._w = w = 1.0 / np.where(k > 0, k, 1.0)
            w_min, w_max = w.min(), w.max()
        self._n_conv = t2 * w_min  # |r|_K^2 below: max|r| < tol for sure
        self._n_far = k.size * t2 * w_max  # |r|_K^2 at or above: max|r| >= tol for sure

    def residual(self, q: np.ndarray, tau: np.ndarray | None = None) -> np.ndarray:
        """Generalised force imbalance (N m, N) at q, zero velocity, controls in data.ctrl
        (``tau``: the actuator forces B @ ctrl, when the caller has them)."""
        if self._B is None:
            self._linear_parts()
        if tau is None:
            tau = self._B @ self.d.ctrl
        return self._res(q, tau + self._k * self._qspring)

    def _res(self, q: np.ndarray, c: np.ndarray) -> np.ndarray:
        """The residual for c = tau + k q_spring: c - k q - qfrc_bias(q); leaves q's
        kinematics (and sites) in data."""
        m, d = self.m, self.d
        self._qpos[:] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_rne(m, d, 0, self._bias)  # gravity only: qvel = 0, qacc ignored
        return c - self._k * q - self._bias

    def residual_mujoco(self, q: np.ndarray) -> np.ndarray:
        """The same imbalance from MuJoCo's full forward pass (reference for tests)."""
        m, d = self.m, self.d
        d.qpos[:] = q
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        return d.qfrc_passive + d.qfrc_actuator - d.qfrc_bias

    # ------------------------------------------------------------ linearisation
    def _gravity_stiffness(self) -> np.ndarray:
        """dQ/dq of the generalised gravity force Q = -qfrc_bias (zero velocity) at the pose of
        the kinematics in data (mj_kinematics + mj_comPos), in closed form.

        Dof j (axis a_j, anchor p_j) carries the subtree of its body: mass M_j, centre of mass
        C_j. Q_j = g . U_j with U_j = M_j a_j x (C_j - p_j) for a hinge, M_j a_j for a slide.
        Moving dof i moves its subtree rigidly: a hinge i (unit rotation a_i) turns U_j by
        a_i x U_j for every j it carries (i = j or an ancestor of j); any dof i below j moves the
        subtree's first mass moment M_j C_j by U_i. With V_i = a_i x g (0 for a slide) that is

            G[j, i] = -U_j . V_i  (i = j or an ancestor of j),   -U_i . V_j  (i below j),

        symmetric, as the Hessian of the gravity potential must be. Only steers the solver: the
        answer is judged on MuJoCo's own forces."""
        opt = self._opt
        g = opt.gravity  # the model's now (tests and users may switch gravity off)
        if opt.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY:
            g = np.zeros(3)
        mass = self._subtreemass[self._dbody][:, None]
        A = self._xaxis if self._jnt_all else self._xaxis[self._jnt]
        Dc = self._subtree_com[self._dbody]
        Dc -= self._xanchor if self._jnt_all else self._xanchor[self._jnt]  # C_j - p_j
        # U_j . V_i = M_j (a_j x d_j) . (a_i x g) = M_j [(d_j.g) a_j - (a_j.g) d_j] . a_i
        W = A * (Dc @ g)[:, None]
        W -= Dc * (A @ g)[:, None]
        W *= mass
        P = W @ A.T
        if not self._all_hinge:  # slide rows: U_j = M_j a_j; slide columns: V_i = 0
            Sg = np.array([[0.0, -g[2], g[1]], [g[2], 0.0, -g[0]], [-g[1], g[0], 0.0]])
            h = self._hinge[:, None]
            P = h * P + (1.0 - h) * mass * (A @ (A @ Sg).T)  # rows a x g = A @ Sg
            P *= self._hinge[None, :]
        self.linearisations += 1
        S = P * self._anc
        S += P.T * self._desc
        return -S

    def _factor(self, q: np.ndarray, r: np.ndarray):
        """Exact Newton step dq, (diag(k) - G) dq = r with G at q (data holds its
        kinematics), and the LU factors of that matrix (None where it is singular)."""
        H = self._gravity_stiffness()
        H *= -1.0
        H.flat[::H.shape[0] + 1] += self._k
        lu, piv, dq, info = lapack.dgesv(H, r)
        if info != 0:  # singular: a least-squares step still lowers |r|_K if any does
            self._lu = None
            return None, None, np.linalg.lstsq(H, r, rcond=None)[0]
        self._lu = (lu, piv, self._k, q)
        return lu, piv, dq

    # ------------------------------------------------------------------ Newton
    def _newton(self, q: np.ndarray, tau: np.ndarray, r: np.ndarray | None = None,
                chord: bool = False) -> np.ndarray | None:
        """Equilibrium for (tau, self._k) from q (``r``: its residual, when known and data holds
        q's kinematics); None if no step lowers the residual or max_iter is spent. On success,
        data holds the kinematics of the returned q.

        Broyden steps (Kelley's inverse-update form, the steps stored) on the last LU factors
        if ``chord`` and k and q are near theirs (K_RTOL, Q_NEAR), else on an exact Newton
        step's at q, while each full
        step contracts |r|_K by CHORD_RATE or better; a slower or shortened step re-linearises
        at the new pose, one that does not lower |r|_K at the old pose. Newton steps backtrack
        until |r|_K drops (Armijo)."""
        c = tau + self._k * self._qspring
        if r is None:
            r = self._res(q, c)
        w, tol, n_conv, n_far = self._w, self.tol, self._n_conv, self._n_far
        nr = (r * r) @ w  # squared energy norm
        if nr < n_conv or (nr < n_far and abs(r).max() < tol):
            return q
        lu = None
        if chord and self._lu is not None:
            lu_, piv_, k_lu, q_lu = self._lu
            if (abs(q - q_lu).max() < Q_NEAR
                    and (k_lu is self._k or (abs(self._k - k_lu) <= K_RTOL * abs(k_lu)).all())):
                lu, piv = lu_, piv_
        rate2 = CHORD_RATE ** 2
        steps, sq = [], []  # Broyden: the full steps taken on these factors, |s|^2
        for _ in range(self.max_iter):
            self.iterations += 1
            if lu is None:
                lu, piv, dq = self._factor(q, r)  # data holds q's kinematics
                fresh = True
                steps, sq = [], []
            else:
                dq = lapack.dgetrs(lu, piv, r)[0]
                for j in range(len(steps) - 1):
                    dq += steps[j + 1] * ((steps[j] @ dq) / sq[j])
                if steps:
                    dq /= 1.0 - (steps[-1] @ dq) / sq[-1]
                fresh = False
            a = 1.0
            while True:
                q1 = q + dq if a == 1.0 else q + a * dq
                r1 = self._res(q1, c)
                n1 = (r1 * r1) @ w
                if n1 < n_conv or (n1 < n_far and abs(r1).max() < tol):
                    return q1  # data holds its kinematics (the last residual)
                ok = n1 <= (1.0 - 1e-4 * a) ** 2 * nr  # Armijo on |r|_K
                if ok or not fresh or a < 2.0 ** -12:
                    break
                a *= 0.5
            if not ok:
                if fresh:
                    return None  # a Newton direction that no step length improves
                lu = None  # a Broyden step that failed: re-linearise at q
                self._res(q, c)
                continue
            if a < 1.0 or lu is None or n1 > rate2 * nr:
                lu = None  # a shortened or slow step: re-linearise at the new pose
            else:
                steps.append(dq)
                sq.append(dq @ dq)
            q, r, nr = q1, r1, n1
        return None

    def _continuation(self, tau: np.ndarray, k: np.ndarray) -> np.ndarray | None:
        """Ramp (tau, k) from the last equilibrium to the target in adaptive sub-steps."""
        if self._anchor is None:
            return None
        q, tau0, k0 = (a.copy() for a in self._anchor)
        s, ds = 0.0, 0.25
        try:
            while s < 1.0:
                s1 = min(1.0, s + ds)
                if s1 < 1.0:
                    self._set_k(k0 + s1 * (k - k0))
                    q1 = self._newton(q, tau0 + s1 * (tau - tau0))
                else:  # the target load exactly
                    self._set_k(k)
                    q1 = self._newton(q, tau)
                if q1 is None:
                    ds *= 0.5
                    if ds < 1.0 / self.max_substeps:
                        return None
                    continue
                q, s = q1, s1
                self.substeps += 1
                ds = min(2.0 * ds, 0.5)
            return q
        finally:
            self._set_k(k)

    def solve(self, q0: np.ndarray | None = None) -> np.ndarray:
        """Equilibrium configuration for the controls in data.ctrl, warm-started at q0.

        Warm-started at the last answer (the same array), its residual comes from the bias
        force MuJoCo gave there and the stiffness and controls now, without a MuJoCo pass
        (bit for bit the residual a pass would give). The first linearisation is taken at q0
        (unless ``reuse_factors``), so the answer depends on q0 and the load only."""
        warm_last = q0 is not None and q0 is self._sol
        q = np.array(self.d.qpos, dtype=float) if q0 is None else np.asarray(q0, dtype=float)
        self.iterations = self.linearisations = self.substeps = 0
        if self._B is None:
            self._linear_parts()
        else:
            self._stiffness()
        k = self._k
        tau = self._B @ self.d.ctrl
        if self._anchor is None:  # the unloaded equilibrium: where continuation starts
            zero = np.zeros_like(tau)
            qa = self._newton(q.copy(), zero)
            if qa is not None:
                self._anchor = (qa, zero, k.copy())
            warm_last = False
        r0 = None
        if warm_last:  # data still holds its kinematics: a converged r0 is re-checked below
            r0 = (tau + k * self._qspring) - k * q - self._sol_bias  # as _res rounds it
        sol = self._newton(q, tau, r0, chord=self.reuse_factors and warm_last)
        if sol is q and r0 is not None:
            sol = self._newton(q, tau)  # r0 from the cache said converged: MuJoCo decides
        if sol is None:
            sol = self._continuation(tau, k)
        if sol is None:
            self._sol = None
            raise RuntimeError("static equilibrium did not converge; lower the command or "
                               "check the stiffness parameters")
        self._anchor = (sol.copy(), tau, k)  # fresh arrays of this solve: nobody edits them
        self._sol, self._sol_bias = sol, self._bias.copy()
        # data holds the kinematics of sol (its last residual); sites are current for tip_poses
        return sol
