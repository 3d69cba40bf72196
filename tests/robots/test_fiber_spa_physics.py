"""Physics of the FiberSPA module against seed 004's figures (qualitative, magnitudes within 2x)."""

import numpy as np
import pytest

from softenvs.envs.base import parse_effects
from softenvs.robots.fiber_spa import kinematics as K
from softenvs.robots.fiber_spa import spec as fs
from softenvs.robots.fiber_spa.env import _with_seed_defaults
from softenvs.sim.simulator import Simulator

ROBOT = fs.fiber_spa_robot()


def _sim(effects=None, gravity=True, robot=ROBOT):
    sim = Simulator(robot, parse_effects(_with_seed_defaults(effects), robot))
    if not gravity:
        sim.model.opt.gravity[:] = 0.0
    return sim


def _tip(sim, p):
    """(theta, phi) in deg and tip position (m) after commanding p (bar) and settling 2 s."""
    sim.command(np.asarray(p, float))
    sim.advance(2.0)
    sim.solve_static()
    pos, rot = sim.tip_poses()
    th, ph = K.configuration_from_tip_rotation(rot[0])
    return np.degrees(th), np.degrees(ph), pos[0]


def _single(i, p):
    u = np.zeros(3)
    u[i] = p
    return u


def test_mass_and_geometry_follow_the_seed():
    import mujoco

    sim = _sim()
    moving = sum(sim.model.body_mass[1:]) - sim.model.body_mass[sim.model.body("base").id]
    assert moving == pytest.approx(fs.MASS_KG, rel=1e-6)  # Section 3.2: 4.4 g
    assert ROBOT.segments[0].radius * 2 == pytest.approx(0.012)  # 12 mm module
    assert sim.model.actuator_gear[:, 0] == pytest.approx(np.full(3, fs.CHAMBER_AREA * 1e5))
    # hanging tip-down: the straight module's axis points along gravity
    mujoco.mj_forward(sim.model, sim.data)
    axis = sim.data.site_xmat[sim.model.site("seg1_tip").id].reshape(3, 3)[:, 2]
    np.testing.assert_allclose(axis, [0, 0, -1], atol=1e-12)


def test_single_chamber_bending_planes_are_eq8s_132_deg():
    sim = _sim()
    dirs = np.degrees(K.chamber_directions(np.deg2rad(fs.PHI_SEP_DEG)))  # 90, -138, -42
    for i in range(3):
        th, ph, pos = _tip(sim, _single(i, 0.2))
        assert abs((ph - dirs[i] + 180) % 360 - 180) < 1.5, (i, ph, dirs[i])
        # the tip moves into the bending plane, away from the chamber
        assert np.degrees(np.arctan2(pos[1], pos[0])) == pytest.approx(dirs[i], abs=1.5)


def test_maximum_single_chamber_bending_matches_section_5_2():
    nominal, asym = _sim(), _sim(["asymmetry"])
    th0 = _tip(nominal, _single(0, 0.4))[0]
    assert th0 == pytest.approx(fs.MAX_BEND_DEG[0], abs=0.5)  # the nominal's calibration
    for i, want in enumerate(fs.MAX_BEND_DEG):  # 92.3, 90.4, 79.5 deg at 0.4 bar
        asym.reset()
        assert _tip(asym, _single(i, 0.4))[0] == pytest.approx(want, abs=1.5), i
    # the nominal module is symmetric in magnitude: chambers 2 and 3 bend like chamber 1
    for i in (1, 2):
        nominal.reset()
        assert _tip(nominal, _single(i, 0.4))[0] == pytest.approx(th0, abs=3.0)


def test_two_chambers_superpose_as_eq8_for_the_pairs_with_chamber_1():
    """Linear regime, no gravity: pairs (1, 2) and (1, 3) follow eq. (8) from the single-chamber
    angles q_i; for pair (2, 3), whose planes are 360 - 2 x 132 = 96 deg apart, the model gives
    the planar vector sum, which eq. (8) as printed (cos 132 deg for every pair) undershoots."""
    sim = _sim(gravity=False)
    q = np.array([_tip(sim, _single(i, 0.1))[0] for i in range(3)])
    qr = np.deg2rad(q)
    for i, j in ((0, 1), (0, 2)):
        sim.reset()
        u = np.zeros(3)
        u[[i, j]] = 0.1
        th, ph, _ = _tip(sim, u)
        qq = np.zeros(3)
        qq[[i, j]] = qr[[i, j]]
        th8, ph8 = K.actuator_to_configuration(qq)
        assert th == pytest.approx(np.degrees(th8), rel=0.02)
        assert abs((ph - np.degrees(ph8) + 180) % 360 - 180) < 1.5
    sim.reset()
    th23, ph23, _ = _tip(sim, [0, 0.1, 0.1])
    planar = np.degrees(np.sqrt(qr[1] ** 2 + qr[2] ** 2 + 2 * qr[1] * qr[2] * np.cos(np.deg2rad(96))))
    assert th23 == pytest.approx(planar, rel=0.02)
    assert ph23 == pytest.approx(-90.0, abs=1.5)
    th8 = np.degrees(K.actuator_to_configuration([0, qr[1], qr[2]])[0])
    assert th23 > 1.3 * th8


def _chamber1_curve(sim, p):
    """Chamber 1 from the preload up, the others at the preload (Section 4.1): the bend in
    chamber 1's plane (deg), zeroed at the preload as the seed's f_i(0) = 0."""
    q = []
    for pi in p:
        u = np.full(3, fs.PRELOAD_BAR)
        u[0] = pi
        _tip(sim, u)
        axis = sim.tip_poses()[1][0][:, 2]
        q.append(np.degrees(np.arctan2(axis[1], axis[2])))
    return np.array(q) - q[0]


def test_table2_stiffness_falls_then_rises_with_the_bend():
    """Table 2 read as eq. (12), K(q) = f_1(q) / q: stiff near straight, softest around 70 deg,
    stiffer again towards the 92.3 deg maximum; the effect's secant curve is that K(q)."""
    top, r = fs.seed_secant_stiffness()
    assert top == pytest.approx(fs.P_MAX_BAR - fs.PRELOAD_BAR)
    a1, q_max = fs.POLY_Q_TO_U[0][-2], fs.MAX_BEND_DEG[0]
    assert r[0] == pytest.approx(a1 * q_max / top, rel=0.02)  # about 4.4
    k = int(np.argmin(r))
    assert 0 < k < len(r) - 1 and 0.7 < r[k] < 0.95 and r[-1] == pytest.approx(1.0)
    assert np.all(np.diff(r[:k + 1]) < 0) and np.all(np.diff(r[k:]) > 0)


def test_stiffening_reproduces_table2s_s_shape_and_magnitudes():
    """With the seed's stiffening, q(u) of chamber 1 has Table 2's S-shape (slow off the preload,
    steepest in the middle, flattening towards 0.4 bar) and follows the seed's curve within a
    factor of two above 0.1 bar; the nominal (constant K) is linear; the effect keeps the
    calibration point (chamber 1 alone at 0.4 bar: 92.3 deg), which the old K0 (1 + 0.6 sum p)
    lowered to 75 deg."""
    stiff, nominal = _sim(["stiffening"]), _sim()
    p = np.linspace(0.05, 0.4, 15)
    seed = fs.seed_curve_q_deg(0, p)
    for q in (_chamber1_curve(stiff, p), seed):
        assert np.all(np.diff(q) > 0)
        slope = np.diff(q) / np.diff(p)
        k = int(np.argmax(slope))
        assert 0.1 < p[k] < 0.25, p[k]  # steepest in the middle ...
        assert slope[0] < 0.5 * slope[k] and slope[-1] < 0.5 * slope[k]  # ... an S
        assert np.all(np.diff(slope[p[1:] > 0.25]) < 0)  # flattening: each increment bends less
    q = _chamber1_curve(stiff, p)
    ratio = q[p >= 0.1] / seed[p >= 0.1]
    assert np.all((ratio > 0.5) & (ratio < 2.0)), ratio
    # the calibration point is kept: chamber 1 alone at 0.4 bar bends as the nominal does
    stiff.reset()
    assert _tip(stiff, _single(0, 0.4))[0] == pytest.approx(fs.MAX_BEND_DEG[0], abs=1.0)
    # constant K: q(0.2) / q(0.4) is one half up to gravity's small share
    q2, q4 = _tip(nominal, _single(0, 0.2))[0], _tip(nominal, _single(0, 0.4))[0]
    assert q2 / q4 == pytest.approx(0.5, abs=0.03)


def _sweep_hq(sim, i, step=0.005):
    up = np.arange(fs.PRELOAD_BAR, fs.P_MAX_BAR + 1e-9, step)
    sim.reset()
    for _ in range(2):  # a first cycle wipes the virgin branch, as the seed's 4 cycles do
        qs = []
        for p in np.r_[up, up[-2::-1]]:
            u = np.full(3, fs.PRELOAD_BAR)
            u[i] = p
            qs.append(_tip(sim, u)[0])
    qs = np.array(qs)
    asc, desc = qs[:len(up)], qs[len(up) - 1:][::-1]
    return 100 * np.mean(np.abs(asc - desc)) / asc.max(), asc, desc


def test_hysteresis_h_q_matches_eq11_per_chamber():
    sim = _sim(["hysteresis"])
    for i, seed_hq in enumerate(fs.H_Q_PERCENT):  # 3.82, 6.70, 2.63 %
        hq, asc, desc = _sweep_hq(sim, i)
        assert hq == pytest.approx(seed_hq, rel=0.1), (i, hq)
        assert np.all(desc[1:-1] >= asc[1:-1] - 1e-9)  # unloading lags: bends more
    # without the effect the two branches coincide
    assert _sweep_hq(_sim(), 0)[0] < 1e-3  # percent: the static solve's tolerance


def test_quantization_gives_the_regulator_staircase():
    """8-bit over 2 bar: the seed's 0.00195 bar sweep moves the tip in 0.0078 bar stairs; below
    the 0.05 bar preload the regulator stays shut."""
    sim = _sim(["quantization"])
    p = np.arange(0.1, 0.2, 0.00195)
    th = np.array([_tip(sim, _single(0, pi))[0] for pi in p])
    steps = np.diff(th)
    assert np.all(steps >= -1e-9)
    moved = steps > 1e-6
    assert 0.15 < moved.mean() < 0.4  # about one command in four changes the output
    stair = 2.0 / 256 * fs.MAX_BEND_DEG[0] / fs.P_MAX_BAR  # deg per regulator step, ~1.8 deg
    assert np.median(steps[moved]) == pytest.approx(stair, rel=0.2)
    sim.reset()
    assert _tip(sim, [0.04, 0.0, 0.0])[0] < 1e-9
    nominal = _sim()
    assert _tip(nominal, [0.04, 0.0, 0.0])[0] > 5.0


def test_blocked_lateral_force_is_the_seeds_order():
    """Section 4.2: 0.33 +- 0.03 N at 0.4 bar, straight. Straight is the linear regime: solve
    K q = tau_p + J^T F with the tip held (J q = 0) on the model's own stiffness, chamber map and
    tip Jacobian, gravity neglected as the seed does."""
    import mujoco

    sim = _sim(gravity=False)
    m, d = sim.model, sim.data
    d.qpos[:] = 0.0
    d.ctrl[:] = _single(0, 0.4)
    mujoco.mj_forward(m, d)
    tau = d.qfrc_actuator.copy()
    Kd = np.diag(m.jnt_stiffness)
    jac = np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, jac, None, m.site("seg1_tip").id)
    R = d.site_xmat[m.site("base_sensor").id].reshape(3, 3)
    J = (R.T @ jac)[:2]  # lateral directions of the module
    Ki = np.linalg.inv(Kd)
    F = -np.linalg.solve(J @ Ki @ J.T, J @ Ki @ tau)
    force = np.linalg.norm(F)
    assert fs.BLOCKED_FORCE_N / 2 < force < 2 * fs.BLOCKED_FORCE_N, force


def test_discretisation_converges():
    coarse, fine = fs.fiber_spa_robot(5), fs.fiber_spa_robot(10)
    pts = [(0.4, 0, 0), (0, 0.3, 0.2), (0.2, 0.2, 0)]
    a = np.array([_tip(_sim(robot=coarse), p)[2] for p in pts])
    b = np.array([_tip(_sim(robot=fine), p)[2] for p in pts])
    workspace = np.linalg.norm(a[0] - _tip(_sim(robot=coarse), [0, 0, 0])[2])
    assert np.max(np.linalg.norm(a - b, axis=1)) < 0.02 * workspace
