"""PaulSegment-v0 physics against seed 001: valve model, workspace, the seed's reported point,
stretch-cord response (negative piezoresistivity, hysteresis, saturation, crosstalk) and the
load tests with extra segments."""

import math

import numpy as np
import pytest

from softenvs.robots.paul_segment import spec as pspec
from softenvs.robots.paul_segment.env import PaulSegmentEnv
from softenvs.robots.paul_segment.pneumatics import BAR, RHO0, R_AIR, PneumaticSpec, ValveBank

DEFLATE = np.full(3, -1000.0)


def _point(env, times):
    """The seed's protocol for one point: full deflation, then the inflation times."""
    env.step(DEFLATE)
    return env.step(np.asarray(times, float))[0]


@pytest.fixture(scope="module")
def grid_points():
    return np.random.default_rng(0).integers(0, 21, (24, 3)) * 50.0


def test_valve_model_against_direct_integration_and_flow_law():
    spec = PneumaticSpec()
    vb = ValveBank(spec)
    # choked inlet flow at 0 bar gauge: dp/dt = C rho0 Ps psi R T / (V0 + P cV)
    Ps, Pa = spec.supply_bar * BAR + spec.atm_pa, spec.atm_pa
    r = Pa / Ps
    psi = math.sqrt(1 - ((r - spec.critical_ratio) / (1 - spec.critical_ratio)) ** 2)
    cv = spec.compliance_m3_per_bar / BAR
    rate = (spec.inlet_conductance * RHO0 * Ps * psi * R_AIR * spec.temperature_k
            / (spec.dead_volume_m3 + Pa * cv))
    assert spec.dpdt(0.0, True) == pytest.approx(rate, rel=1e-12)
    # the tabulated trajectory equals a fine explicit integration of the same ODE
    p, h = 0.0, 1e-5
    for _ in range(int(0.6 / h)):
        p += h * float(spec.dpdt(p, True))
    assert vb.open_for(np.zeros(1), np.array([0.6]))[0] == pytest.approx(p, rel=2e-3)
    # autonomous ODE: 300 ms then 275 ms is 575 ms
    a = vb.open_for(vb.open_for(np.zeros(1), [0.3]), [0.275])
    assert a[0] == pytest.approx(vb.open_for(np.zeros(1), [0.575])[0], rel=1e-4)
    # time -> pressure is increasing, concave (a fuller bladder takes less air per ms) and
    # bounded by the supply; 1000 ms of exhaust empties even a bladder at supply pressure
    ts = np.arange(0, 1050, 50) / 1e3
    ps = np.array([vb.open_for(np.zeros(1), [t])[0] for t in ts])
    assert np.all(np.diff(ps) > 0) and np.all(np.diff(ps, 2) < 0)
    assert ps[-1] < spec.supply_bar * BAR
    assert vb.open_for(np.array([spec.supply_bar * BAR]), [-1.0])[0] == 0.0


def test_workspace_is_about_the_seeds_10_cm_square(grid_points):
    env = PaulSegmentEnv(noise=False)
    env.reset(seed=0)
    tips = np.array([_point(env, t)[3:6] for t in grid_points]) * 1e3
    for axis in (0, 1):
        extent = np.ptp(tips[:, axis])
        assert 50.0 < extent < 200.0, extent  # seed Fig. 13: "a 10 cm square"
    assert np.all(tips[:, 2] > 85.0) and np.all(tips[:, 2] < 125.0)  # hangs ~100 mm down


def test_seed_point_575_800_0_ms():
    """Seed Fig. 14: (575, 800, 0) ms reaches (16, 30, 97) mm; bladder 3 stays empty."""
    env = PaulSegmentEnv(noise=False)
    env.reset(seed=0)
    tip = _point(env, [575, 800, 0])[3:6] * 1e3
    lateral = np.hypot(tip[0], tip[1])
    seed_lateral = math.hypot(16, 30)
    assert seed_lateral / 2 < lateral < 2 * seed_lateral
    assert abs(tip[2] - 97.0) < 97.0 / 2
    # it bends away from bladders 1 and 2, toward bladder 3's side
    d3 = env.robot.bladder_directions()[2]
    assert tip[:2] @ d3 / lateral > 0.8


def test_bladder_bends_away_and_its_cord_reads_lower_voltage_monotonically():
    env = PaulSegmentEnv(noise=False)
    obs, _ = env.reset(seed=0)
    v_rest = obs[:3]
    dirs = env.robot.bladder_directions()
    for i in range(3):
        volts, tips = [], []
        for t in range(100, 1100, 100):
            a = np.zeros(3)
            a[i] = t
            o = _point(env, a)
            volts.append(o[:3])
            tips.append(o[3:5])
        volts, tips = np.array(volts), np.array(tips)
        assert np.all(np.diff(volts[:, i]) < 0)  # stretched cord: lower R, lower voltage
        others = [j for j in range(3) if j != i]
        assert np.all(volts[-1, others] > v_rest[others])  # the bend shortens the other cords
        assert tips[-1] @ dirs[i] / np.linalg.norm(tips[-1]) < -0.99  # away from bladder i
        assert np.all(np.diff(np.linalg.norm(tips, axis=1)) > 0)


def _cord_cycle(effects):
    """Inflate bladder 1 in 50 ms inlet steps to 1000 ms, then exhaust in 50 ms steps."""
    env = PaulSegmentEnv(noise=False, effects=effects)
    obs, _ = env.reset(seed=0)
    up, down = [(env.sim.cord_strain()[0], obs[0])], []
    for _ in range(20):
        obs = env.step(np.array([50.0, 0, 0]))[0]
        up.append((env.sim.cord_strain()[0], obs[0]))
    down.append(up[-1])
    while env.sim.effective()[0] > 0:
        obs = env.step(np.array([-50.0, 0, 0]))[0]
        down.append((env.sim.cord_strain()[0], obs[0]))
    return np.array(up), np.array(down)


def test_cord_hysteresis_loop_with_sensor_nonlinearity():
    up, down = _cord_cycle(["sensor_nonlinearity"])
    assert np.all(np.diff(up[:, 0]) > 0) and np.all(np.diff(down[:, 0]) < 0)
    # both branches monotone (seed Fig. 4b: no two lengths share a voltage on a branch)
    assert np.all(np.diff(up[:, 1]) < 0) and np.all(np.diff(down[:, 1]) > 0)
    # relaxing branch below the stretching branch at the same strain: a loop
    e = np.linspace(up[0, 0] + 0.02, up[-1, 0] - 0.02, 30)
    v_up = np.interp(e, up[:, 0], up[:, 1])
    v_down = np.interp(e, down[::-1, 0], down[::-1, 1])
    gap = v_up - v_down
    swing = up[0, 1] - up[-1, 1]
    assert np.all(gap > 0) and 0.02 * swing < gap.max() < 0.3 * swing
    assert down[-1, 1] == pytest.approx(up[0, 1], abs=1e-9)  # returns to its rest voltage
    # nominal cords: one curve, no loop
    up0, down0 = _cord_cycle(None)
    gap0 = np.interp(e, up0[:, 0], up0[:, 1]) - np.interp(e, down0[::-1, 0], down0[::-1, 1])
    assert np.abs(gap0).max() < 1e-3
    # saturation: the nonlinear cord's resistance drop flattens at large strain
    fx = PaulSegmentEnv(effects={"sensor_nonlinearity": {"hysteresis": 0.0}}).sim
    resp = fx._response_fx[0]
    strains = np.linspace(0.2, 0.6, 5)
    x = np.array([resp.sensor_response(np.full(3, s))[0] for s in strains])
    assert np.all(np.diff(x, 2) < 0) and x[-1] < fx.robot.sensors.gauge * 0.6


def test_crosstalk_stretches_the_other_cords_only():
    nom = PaulSegmentEnv(noise=False)
    xt = PaulSegmentEnv(noise=False, effects={"crosstalk": {"gain": 0.05}})
    nom.reset(seed=0)
    xt.reset(seed=0)
    a = np.array([800.0, 0, 0])
    on, ox = _point(nom, a), _point(xt, a)
    np.testing.assert_allclose(ox[3:6], on[3:6], atol=1e-12)  # the body is unchanged
    assert ox[0] == pytest.approx(on[0], abs=1e-12)  # its own cord sees only the others' swelling
    assert np.all(ox[1:3] < on[1:3] - 0.05)  # the swelling stretches cords 2 and 3


def test_payload_segments_pull_the_tip_back_and_stretch_the_segment(grid_points):
    """Seed section 4.3: one and two extra non-actuated segments (125 mm, 187 g each)."""
    tips, rest = [], []
    for n in (0, 1, 2):
        env = PaulSegmentEnv(noise=False, effects={"payload": {"segments": n}})
        obs, _ = env.reset(seed=0)
        rest.append(obs[5])
        tips.append(np.array([_point(env, t)[3:6] for t in grid_points]) * 1e3)
    assert rest[0] < rest[1] < rest[2] < rest[0] + 2e-3  # axial stretch under the weight, < 2 mm
    lat = [np.hypot(t[:, 0], t[:, 1]) for t in tips]
    moved = lat[0] > 5.0
    assert np.all(lat[1][moved] < lat[0][moved]) and np.all(lat[2][moved] < lat[1][moved])
    # tip shift vs the unloaded segment, compared with the seed's errors of its controller
    # trained without load (9.27 mm with one extra segment, 11.83 mm with two)
    for n, seed_mm in ((1, 9.27), (2, 11.83)):
        shift = np.linalg.norm(tips[n] - tips[0], axis=1).mean()
        assert seed_mm / 2 < shift < 2 * seed_mm, (n, shift)


def test_extra_segments_swing_longer_after_a_fast_command():
    """Seed: oscillations with added modules, absent with a single segment."""
    spread = []
    for n in (0, 2):
        env = PaulSegmentEnv(noise=False, step_mode="dynamic", control_period=0.025,
                             effects={"payload": {"segments": n}} if n else None)
        env.reset(seed=0)
        xs = [env.step(np.array([1000.0, 0, 0]) if k == 0 else np.zeros(3))[0][3]
              for k in range(60)]
        spread.append(np.ptp(xs[40:]))  # motion left 1.0-1.5 s after the command
    assert spread[1] > 3 * spread[0]


def test_discretisation_converges_and_statics_balance_mujoco_forces():
    tips = []
    for n in (6, 12):
        env = PaulSegmentEnv(noise=False, n_links=n)
        env.reset(seed=0)
        tips.append(env.step(np.array([1000.0, 300.0, 0.0]))[0][3:6])
        q = env.sim.solver.solve()
        assert np.abs(env.sim.solver.residual_mujoco(q)).max() < 1e-7
    assert np.linalg.norm(tips[1] - tips[0]) < 0.02 * 0.08  # < 2 % of the 80 mm workspace
