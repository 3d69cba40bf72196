"""Constant-curvature kinematics (eq. 5) and the redundant IK with the constraints of eq. (6)."""

import numpy as np
import pytest

from softenvs.agents.seed000.cc import (CCRedundantIK, Geometry, bend_angle, bend_radius, cc_rotation,
                               cc_state)
from softenvs.robots.pneumatic.spec import RobotSpec
from softenvs.sim.simulator import Simulator


def test_bend_angle_inverts_bend_radius():
    th = np.linspace(0, 1.5, 40)
    np.testing.assert_allclose(bend_angle(bend_radius(th, 22.0), 22.0), th, atol=1e-10)
    assert bend_radius(1e-6, 22.0) == pytest.approx(11e-6)


def test_rotation_bends_the_axis_toward_phi():
    R = cc_rotation(0.3, np.pi / 2)
    np.testing.assert_allclose(R @ [0, 0, 1], [0, np.sin(0.3), np.cos(0.3)], atol=1e-12)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)


def test_eq5_matches_the_simulated_robot_without_gravity():
    """The flagship's hinges give constant curvature; eq. (5) must predict its distal tip."""
    robot = RobotSpec()
    sim = Simulator(robot, [])
    sim.model.opt.gravity[:] = 0.0
    g = Geometry.from_robot(robot)
    assert g.as_tuple() == pytest.approx((22.0, 22.0, 3.0))

    def tips(p):
        sim.reset()
        sim.command(np.asarray(p, float))
        sim.advance(2.0)
        return sim.measure(noise=False) * 1e3

    rest = tips(np.zeros(6))
    o2 = rest[1] - rest[0]
    for p in ([1.6, 0, 0, 0, 1.2, 0.3], [0, 0.8, 0, 1.2, 0, 0], [0.5, 0, 1.5, 0, 1.0, 1.0]):
        t = tips(p) - rest
        local = g.local_distal(t[0], t[1], o2)
        Z = np.r_[t[0, :2], local[:2]]
        np.testing.assert_allclose(g.distal_tip(Z), t[1], atol=0.05)  # mm
        np.testing.assert_allclose(g.distal_tip_xy(*Z), t[1, :2], atol=0.05)


def _angles(Z, g):
    th1, ph1, _ = cc_state(Z[:2], g.L1)
    th2, ph2, _ = cc_state(Z[2:], g.L2)
    return th1, ph1, th2, ph2


@pytest.mark.parametrize("seed", range(3))
def test_free_solution_reaches_and_respects_theta_max(seed):
    rng = np.random.default_rng(seed)
    ik = CCRedundantIK(theta_max=(0.3, 0.35))
    g = ik.geometry
    for _ in range(8):
        # reachable by construction: the tip of a random admissible configuration
        Ztrue = np.r_[rng.uniform(-1, 1, 2) * ik.r_max[0] * 0.6,
                      rng.uniform(-1, 1, 2) * ik.r_max[1] * 0.6]
        target = g.distal_tip(Ztrue)[:2]
        sol = ik.solve(target)
        assert sol.residual < 5e-3  # mm
        th1, _, th2, _ = _angles(sol.Z, g)
        assert th1 <= 0.3 + 1e-6 and th2 <= 0.35 + 1e-6
        assert ik.satisfied(sol.Z, target)


def test_theta_max_binds_on_a_target_out_of_reach():
    ik = CCRedundantIK(theta_max=(0.2, 0.2))
    sol = ik.solve([40.0, 0.0])
    th1, _, th2, _ = _angles(sol.Z, ik.geometry)
    assert th1 == pytest.approx(0.2, abs=1e-5) and th2 == pytest.approx(0.2, abs=1e-5)
    assert sol.residual > 1.0


@pytest.mark.parametrize("R,r", [(4.5, 2.0), (4.5, 2.5), (6.0, 2.5)])
def test_s_shape_satisfies_all_of_eq6(R, r):
    g = Geometry()
    ik = CCRedundantIK(theta_max=(float(bend_angle(r, g.L1)), 0.4), s_shape=True, geometry=g)
    for a in np.linspace(0, 2 * np.pi, 7, endpoint=False):
        pd = R * np.array([np.cos(a), np.sin(a)])
        sol = ik.solve(pd)
        assert sol.residual < 0.02  # mm
        th1, ph1, th2, ph2 = _angles(sol.Z, g)
        assert th1 <= ik.theta_max[0] + 1e-6 and th2 <= ik.theta_max[1] + 1e-6
        assert np.cos(ph2 - (ph1 + np.pi)) == pytest.approx(1.0, abs=1e-6)  # phi2 = phi1 + pi
        ps = ik.tip(np.r_[sol.Z[:2], 0.0, 0.0])
        assert (ps - pd) @ pd > 0  # the distal segment bends back from the unbent reference
        assert sol.Z[:2] @ pd > 0  # the proximal bends toward the target
        assert np.linalg.norm(sol.Z[:2]) == pytest.approx(r, rel=0.05)  # theta_1,max sets r
        assert ik.satisfied(sol.Z, pd)


def test_solve_path_warm_starts_to_the_same_answers():
    ik = CCRedundantIK(theta_max=(0.35, 0.35))
    t = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    path = 5 * np.stack([np.cos(t), np.sin(t)], axis=1)
    Z = ik.solve_path(path)
    cold = np.array([ik.solve(p).Z for p in path])
    np.testing.assert_allclose(ik.tip(Z), path, atol=5e-3)
    np.testing.assert_allclose(Z, cold, atol=0.05)
