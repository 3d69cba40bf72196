"""The static solver's closed-form gravity stiffness (softenvs.sim.statics) is MuJoCo's: it
equals central finite differences of the residual built from mj_rne, on a hinge chain (the
flagship) and on trees with slides (TrunkArm, PaulSegment), at bent poses; and Newton with it
converges quadratically."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import softenvs  # noqa: F401  (registers the envs)


def _gravity(m, d, q):
    """MuJoCo's generalised gravity force -qfrc_bias at q, zero velocity (N m, N)."""
    d.qpos[:] = q
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    return -d.qfrc_bias.copy()


def _fd_jacobian(m, q, h=1e-6):
    """Central differences dQ/dq of MuJoCo's gravity force (N m/rad, N/m)."""
    d = mujoco.MjData(m)
    J = np.empty((q.size, q.size))
    for i in range(q.size):
        qp, qm = q.copy(), q.copy()
        qp[i] += h
        qm[i] -= h
        J[:, i] = (_gravity(m, d, qp) - _gravity(m, d, qm)) / (2 * h)
    return J


@pytest.mark.parametrize("env_id", ["SoftPneumatic2Seg-v0", "TrunkArm-v0", "PaulSegment-v0"])
def test_gravity_stiffness_is_the_finite_difference_of_mujocos_forces(env_id):
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    s = env.sim.solver
    rng = np.random.default_rng(3)
    tau = np.zeros(env.model.nv)
    for _ in range(3):
        q = rng.uniform(-0.3, 0.3, env.model.nq)
        s.residual(q, tau)  # kinematics of q in data
        G = s._gravity_stiffness()
        G_fd = _fd_jacobian(env.model, q)
        scale = np.abs(G_fd).max()
        assert scale > 1e-4  # gravity matters at these poses
        np.testing.assert_allclose(G, G_fd, atol=1e-6 * scale)
        np.testing.assert_allclose(G, G.T, atol=1e-12 * scale)


def test_newton_converges_quadratically_from_rest_to_a_far_command():
    """Exact Newton steps square the error (a fixed chord only shrinks it by a constant
    factor), and the solver's equilibrium balances MuJoCo's full forward forces."""
    env = gym.make("SoftPneumatic2Seg-v0", noise=False).unwrapped
    env.reset(seed=0)
    s = env.sim.solver
    env.sim.data.ctrl[:] = [1.6, 0.2, 0.0, 0.0, 1.4, 0.9]
    tau = s._B @ env.sim.data.ctrl
    q0 = env.sim.q.copy()
    q, e = q0.copy(), []
    for _ in range(4):
        r = s.residual(q, tau)
        e.append(np.abs(r).max())
        q = q + s._factor(q, r)[2]  # exact Newton: G at q (data holds its kinematics)
    assert e[0] > 1e-3
    assert e[2] / e[1] < 0.1 * e[1] / e[0]  # the contraction itself contracts
    assert e[3] < 1e-12
    sol = s.solve(q0)
    assert np.abs(s.residual_mujoco(sol)).max() < s.tol + 1e-12
    np.testing.assert_allclose(sol, q, atol=1e-7)
