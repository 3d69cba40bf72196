"""TrunkArm-v0's quasi-static solve (softenvs.sim.statics): far commands and the way back to rest
converge, to a stable equilibrium of MuJoCo's own forces.

The standing arm's gravity stiffness changes a lot with the bend, so a chord Jacobian from
another pose can diverge; the solver re-linearises, backtracks on the residual and, as a last
resort, ramps the load from the last equilibrium."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import softenvs  # noqa: F401  (registers the envs)

# the solver's tolerance (N m for hinges, N for slides) plus the roundoff between its forces and
# those of MuJoCo's full mj_forward
TOL = 1e-9 + 1e-12
REPORTED = np.array([0, 120, 120, 0, 0, 120, 120, 120, 0, 120, 120, 120], dtype=np.float32)


def _make():
    return gym.make("TrunkArm-v0", noise=False).unwrapped


def _min_stiffness_eig(sim) -> float:
    """Smallest eigenvalue of the K-scaled symmetric stiffness -dr/dq at the solution (> 0:
    a stable equilibrium, a minimum of the potential), by finite differences."""
    s, q = sim.solver, sim.q.copy()
    tau = s._B @ sim.data.ctrl
    r0 = s.residual(q, tau)
    J = np.empty((q.size, q.size))
    for i in range(q.size):
        qq = q.copy()
        qq[i] += 1e-6
        J[:, i] = (s.residual(qq, tau) - r0) / 1e-6
    w = 1.0 / np.sqrt(sim.model.jnt_stiffness[sim.model.dof_jntid])
    H = -(J + J.T) / 2 * w[:, None] * w[None, :]
    return float(np.linalg.eigvalsh(H).min())


def test_reported_sequence_then_reset_returns_to_rest():
    """The report: reset(5), 0/120/120/0 0/120/120/120 kPa per segment x3, reset(5) raised
    "did not converge". Now each solve balances MuJoCo's forces and the reset is a fresh env's."""
    env = _make()
    env.reset(seed=5)
    for a in (np.array([0, 120, 120, 0] * 3, np.float32), REPORTED, REPORTED):
        env.step(a)
        assert np.abs(env.sim.solver.residual_mujoco(env.sim.q)).max() < TOL
    assert np.abs(env.sim.q).max() > 0.3  # strongly bent (rad per link)
    obs, info = env.reset(seed=5)
    fresh = _make()
    fresh_obs, fresh_info = fresh.reset(seed=5)
    np.testing.assert_allclose(env.sim.q, fresh.sim.q, atol=1e-9)  # the rest pose again
    np.testing.assert_allclose(obs, fresh_obs, atol=1e-9)
    np.testing.assert_allclose(info["reward_distance"], fresh_info["reward_distance"], atol=1e-12)


def test_bang_bang_commands_from_rest_and_in_sequence_reach_stable_equilibria():
    """300 seeded random bang-bang commands (each chamber 0 or 120 kPa) from rest, and 300 in
    sequence (each warm-started at the previous bent pose): all converge to |r| < tol of
    MuJoCo's full forward forces, at a minimum of the potential."""
    env = _make()
    rng = np.random.default_rng(2026)
    for k in range(600):
        if k < 300:
            env.reset(seed=k)
        u = (rng.integers(0, 2, 12) * 120).astype(np.float32)
        env.step(u)
        sim = env.sim
        assert np.abs(sim.solver.residual_mujoco(sim.q)).max() < TOL, (k, u)
        if k % 10 == 0:
            assert _min_stiffness_eig(sim) > 0.0, (k, u)


def test_load_continuation_reaches_the_direct_solution():
    """With too few Newton steps for the jump from rest (one fewer than the direct solve
    takes), the solver ramps the load in sub-steps from the last equilibrium and lands on the
    direct solve's equilibrium."""
    ref = _make()
    ref.reset(seed=0)
    ref.step(REPORTED)
    q_ref = ref.sim.q.copy()
    direct = ref.sim.solver.iterations
    assert direct > 1

    env = _make()
    env.reset(seed=0)
    env.sim.solver.max_iter = direct - 1
    env.step(REPORTED)
    s = env.sim.solver
    assert s.substeps > 1
    assert np.abs(s.residual_mujoco(env.sim.q)).max() < TOL
    np.testing.assert_allclose(env.sim.q, q_ref, atol=1e-9)
