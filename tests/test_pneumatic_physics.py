"""Physics of the flagship model: the behaviours the seed describes, asserted."""

import numpy as np
import pytest

from conftest import make_sim, static_tips
from softenvs.robots.pneumatic.spec import RobotSpec


def test_zero_pressure_straight_without_gravity_and_sags_along_gravity(robot):
    flat = static_tips(make_sim(robot, gravity=False), np.zeros(6))
    np.testing.assert_allclose(flat[0], [0, 0, 0.057], atol=1e-9)
    np.testing.assert_allclose(flat[1], [0, 0, 0.082], atol=1e-9)
    sag = static_tips(make_sim(robot), np.zeros(6))
    # roll 0: gravity along robot +x; sag grows toward the tip and stays in that plane
    assert 0 < sag[0, 0] < sag[1, 0] < 0.01
    assert abs(sag[1, 1]) < 1e-9


@pytest.mark.parametrize("chamber", range(6))
def test_one_chamber_bends_away_from_it(robot, chamber):
    sim = make_sim(robot, gravity=False)
    p = np.zeros(6)
    p[chamber] = 1.2
    tips = static_tips(sim, p)
    seg = chamber // 3
    d = robot.chamber_directions(seg)[chamber % 3]
    # displacement of the tip of the actuated segment relative to its base frame
    disp = tips[seg][:2] - (tips[seg - 1][:2] if seg else 0)
    assert np.dot(disp / np.linalg.norm(disp), d) < -0.99
    assert np.linalg.norm(disp) > 1e-3


def test_workspace_symmetric_under_120_deg_rotation(robot):
    sim = make_sim(robot, gravity=False)
    rng = np.random.default_rng(3)
    c, s = np.cos(2 * np.pi / 3), np.sin(2 * np.pi / 3)
    R = np.array([[c, -s], [s, c]])
    for _ in range(10):
        p = rng.uniform(0, 1.8, 6)
        a = static_tips(sim, p)
        # chamber j's pressure moved to chamber j+1 in both segments: workspace rotates by 120 deg
        p_rot = np.r_[np.roll(p[:3], 1), np.roll(p[3:], 1)]
        b = static_tips(sim, p_rot)
        # serial hinge pairs break the symmetry only at second order: < 0.01 mm over ~20 mm
        np.testing.assert_allclose(b[:, :2], (R @ a[:, :2].T).T, atol=1e-5)
        np.testing.assert_allclose(b[:, 2], a[:, 2], atol=1e-5)


def _loop_area(width, chamber=False):
    robot = RobotSpec()
    key = "chamber_width_bar" if chamber else "width_bar"
    other = "width_bar" if chamber else "chamber_width_bar"
    sim = make_sim(robot, {"hysteresis": {key: [width, width], other: [0, 0]}}, gravity=False)
    ps = np.r_[np.linspace(0, 1.6, 17), np.linspace(1.6, 0, 17)]
    x = []
    for p in ps:
        x.append(static_tips(sim, [p, 0, 0, 0, 0, 0])[0, 0])
    x = np.array(x)
    up, down = x[:17], x[17:][::-1]
    return np.trapezoid(np.abs(up - down), ps[:17]), up, down


@pytest.mark.parametrize("chamber", [False, True], ids=["bending_friction", "chamber_wall"])
def test_hysteresis_loop_area_grows_with_width_and_vanishes_at_zero(chamber):
    a0, up0, down0 = _loop_area(0.0, chamber)
    a1, up1, down1 = _loop_area(0.05, chamber)
    a2, _, _ = _loop_area(0.15, chamber)
    assert a0 < 1e-12
    assert 0 < a1 < a2
    # loading lags unloading: on the way up the tip has moved less (x less negative)
    assert np.all(up1[1:-1] >= down1[1:-1] - 1e-12)


def test_hysteresis_is_path_dependent_like_seed_000_fig2():
    robot = RobotSpec()
    sim = make_sim(robot, {"hysteresis": {"width_bar": [0.15, 0.15],
                                          "chamber_width_bar": [0, 0]}}, gravity=False)
    static_tips(sim, [1.6, 0, 0, 0, 0, 0])
    a = static_tips(sim, [1.6, 1.6, 0, 0, 0, 0])
    sim.reset()
    static_tips(sim, [0, 1.6, 0, 0, 0, 0])
    b = static_tips(sim, [1.6, 1.6, 0, 0, 0, 0])
    assert np.linalg.norm(a[0] - b[0]) > 1e-4


def _eta2(tips, rots, l2):
    return tips[1] - (tips[0] + rots[0] @ np.array([0, 0, l2]))


@pytest.mark.parametrize("with_crosstalk", [False, True])
def test_crosstalk_moves_the_other_segment_both_ways(robot, with_crosstalk):
    effects = {"crosstalk": {}} if with_crosstalk else {}
    sim = make_sim(robot, effects, gravity=False)
    l2 = robot.segments[1].length + robot.connector_length
    static_tips(sim, [1.2, 0, 0, 0, 0, 0])
    pos, rot = sim.tip_poses()
    eta2 = np.linalg.norm(_eta2(pos, rot, l2))
    sim.reset()
    rest = static_tips(sim, np.zeros(6))[0]
    moved = static_tips(sim, [0, 0, 0, 1.2, 0, 0])[0]
    eta1 = np.linalg.norm(moved - rest)
    if with_crosstalk:
        assert eta2 > 3e-4 and eta1 > 3e-4  # fractions of a mm, as in seed 000 and the real logs
    else:
        assert eta2 < 1e-9 and eta1 < 1e-9


def test_creep_approaches_final_pose_with_its_time_constant(robot):
    tau = 0.7
    sim = make_sim(robot, {"creep": {"fraction": 0.4, "tau_s": tau, "fraction_slow": 0.0}},
                   gravity=False)
    p = [1.5, 0, 0, 0, 0, 0]
    x0 = static_tips(sim, np.zeros(6), settle=20)[1, 0]
    sim.command(p)
    first = sim.measure(noise=False)[1, 0]
    sim.advance(tau)
    at_tau = sim.measure(noise=False)[1, 0]
    sim.advance(30)
    final = sim.measure(noise=False)[1, 0]
    # 60 % appears at once, the rest decays as exp(-t / tau): remaining share at tau is 0.4/e
    assert (first - x0) / (final - x0) == pytest.approx(0.6, abs=0.02)
    assert (final - at_tau) / (final - x0) == pytest.approx(0.4 * np.exp(-1), abs=0.02)


def test_payload_increases_sag(robot):
    light = static_tips(make_sim(robot), np.zeros(6))
    heavy = static_tips(make_sim(robot, {"payload": {"mass_kg": 0.01}}), np.zeros(6))
    assert heavy[1, 0] > light[1, 0] + 1e-3
    assert heavy[1, 0] - light[1, 0] > heavy[0, 0] - light[0, 0] > 0


def test_delay_holds_the_previous_pose(robot):
    sim = make_sim(robot, {"delay": {"delay_s": 0.5}}, gravity=False)
    sim.command([1.5, 0, 0, 0, 0, 0])
    assert np.allclose(sim.measure(noise=False)[0], [0, 0, 0.057], atol=1e-9)
    sim.advance(0.49)
    assert np.allclose(sim.measure(noise=False)[0], [0, 0, 0.057], atol=1e-9)
    sim.advance(0.02)
    assert sim.measure(noise=False)[0, 0] < -1e-3


def test_stiffening_reduces_bending_more_at_high_pressure(robot):
    lin = make_sim(robot, gravity=False)
    stiff = make_sim(robot, {"stiffening": {"beta_per_bar": [0.5, 0.5]}}, gravity=False)
    r = [static_tips(stiff, [p, 0, 0, 0, 0, 0])[0, 0] / static_tips(lin, [p, 0, 0, 0, 0, 0])[0, 0]
         for p in (0.4, 1.6)]
    assert 1 > r[0] > r[1]


def test_drift_softens_over_time(robot):
    sim = make_sim(robot, {"drift": {"softening_per_hour": 1.0}})
    early = static_tips(sim, np.zeros(6))[1, 0]
    sim.advance(3600)
    late = sim.measure(noise=False)[1, 0]
    assert late > early * 1.5  # twice the compliance after an hour: sag grows


def test_asymmetry_changes_one_chamber_only(robot):
    sim = make_sim(robot, {"asymmetry": {"gain": [1, 1.3, 1, 1, 1, 1],
                                         "angle_deg": [0, 0, 0, 0, 0, 0]}}, gravity=False)
    ref = make_sim(robot, gravity=False)
    for ch, ratio in ((0, 1.0), (1, 1.3)):
        p = np.zeros(6)
        p[ch] = 0.5
        a = np.linalg.norm(static_tips(sim, p)[0, :2])
        b = np.linalg.norm(static_tips(ref, p)[0, :2])
        assert a / b == pytest.approx(ratio, rel=0.03)


def test_quantization_staircase(robot):
    sim = make_sim(robot, {"quantization": {"step_bar": 0.1, "deadband_bar": 0.08}},
                   gravity=False)
    xs = [static_tips(sim, [p, 0, 0, 0, 0, 0])[0, 0] for p in (0.05, 0.51, 0.54, 0.56)]
    assert xs[0] == pytest.approx(0.0, abs=1e-12)
    assert xs[1] == pytest.approx(xs[2], abs=1e-12)
    assert xs[3] < xs[2] - 1e-5


def test_discretisation_converges(robot):
    rng = np.random.default_rng(0)
    P = rng.uniform(0, 1.8, (30, 6))
    tips = {}
    for n in (5, 10):
        sim = make_sim(robot.replace(n_links=n))
        tips[n] = np.array([static_tips(sim, p)[1] for p in P])
    size = np.ptp(tips[10][:, :2], axis=0).max()
    err = np.linalg.norm(tips[5] - tips[10], axis=1).max()
    assert size > 0.01
    assert err < 0.02 * size


def test_quasistatic_matches_time_stepping_with_every_effect(robot):
    from softenvs.effects import REGISTRY

    effects = {n: {} for n in REGISTRY}
    a, b = make_sim(robot, effects), make_sim(robot, effects)
    rng = np.random.default_rng(1)
    for _ in range(3):
        p = rng.uniform(0, 1.8, 6)
        ya = static_tips(a, p)
        b.step_dynamic(p, 2.0)
        yb, _ = b.tip_poses()
        assert np.abs(ya - yb).max() < 1e-5  # 0.01 mm


def test_static_residual_equals_mujoco_forward_forces(robot):
    sim = make_sim(robot, {"crosstalk": {}, "asymmetry": {}})
    rng = np.random.default_rng(5)
    sim.solve_static()
    for _ in range(5):
        q = rng.normal(0, 0.05, sim.model.nq)
        sim.data.ctrl[:] = rng.uniform(0, 1.8, sim.nu)
        np.testing.assert_allclose(sim.solver.residual(q), sim.solver.residual_mujoco(q),
                                   atol=1e-12)
