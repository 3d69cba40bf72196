"""ScissorDTPM-v0 physics against seed 002: the analytic-vs-actual error of Fig. 3 and Table III
(Y errors dominate, grow toward folded configurations and with load, ~110 mm at the folded end
under 300 g), clearance's direction memory, the 12-bit encoder staircase, and the log
synthesiser's determinism."""

import numpy as np
import pytest

from softenvs.envs.base import parse_effects
from softenvs.robots.scissor_dtpm import kinematics as K
from softenvs.robots.scissor_dtpm import spec as S
from softenvs.robots.scissor_dtpm.sim import ScissorSim
from softenvs.robots.scissor_dtpm.synth import synth

ROBOT = S.RobotSpec()
GRID = np.linspace(K.PWM_MIN, K.PWM_MAX, 5)


def make(effects):
    return ScissorSim(ROBOT, parse_effects(effects, ROBOT))


def error_map(load_kg):
    """Simulated minus analytic platform position (m) over a 5 x 5 PWM grid, all effects on."""
    sim = make({"clearance": {}, "compliance": {}, "quantization": {},
                "payload": {"mass_kg": load_kg}})
    err = np.zeros((5, 5, 2))
    for i, p1 in enumerate(GRID):
        for j, p2 in enumerate(GRID):
            sim.command([p1, p2])
            sim.solve_static()
            err[i, j] = sim.platform_position() - K.forward_kinematics(
                *K.pwm_to_angle([p1, p2]), point="center")
    return err


@pytest.fixture(scope="module")
def maps():
    return {0.0: error_map(0.0), 0.3: error_map(0.3)}


def test_fig3_y_errors_dominate_and_the_platform_sags(maps):
    for load, e in maps.items():
        rms_x, rms_y = np.sqrt((e[..., 0] ** 2).mean()), np.sqrt((e[..., 1] ** 2).mean())
        assert rms_y > 3 * rms_x, (load, rms_x, rms_y)
        assert np.all(e[..., 1] < 0)  # actual below analytic: gravity, along -Y


def test_fig3_y_error_grows_toward_folded_configurations(maps):
    for e in maps.values():
        ey = np.abs(e[..., 1])
        folded, deployed = ey[-1, -1], ey[0, 0]  # pwm 1700 (5 deg) vs 1100 (65 deg)
        assert folded > 2 * deployed
        # along the diagonal, |eY| falls as the platform rises (Y grows)
        diag = np.array([ey[k, k] for k in range(5)])  # pwm 1100 -> 1700: deployed -> folded
        assert diag[0] < diag[2] < max(diag[3], diag[4])


def test_fig3d_load_effect_larger_when_folded_and_magnitude(maps):
    d_load = np.abs(maps[0.3][..., 1]) - np.abs(maps[0.0][..., 1])
    assert np.all(d_load > 0)  # more load, more sag everywhere
    assert d_load[-1, -1] > 2 * d_load[0, 0]  # folded: far more affected by the load
    worst = np.abs(maps[0.3][..., 1]).max()
    assert 0.055 < worst < 0.22, worst  # seed: ~110 mm at 300 g, within a factor of two
    # Table III: analytic-model y errors at 0 g reach ~24-84 mm (factor-two band)
    assert 0.012 < np.abs(maps[0.0][..., 1]).max() < 0.17


def test_compliance_sag_is_linear_in_load():
    sag = []
    for m in (0.0, 0.15, 0.3):
        sim = make({"compliance": {}, "payload": {"mass_kg": m}} if m else ["compliance"])
        sim.command([1500, 1500])
        sim.solve_static()
        sag.append(sim.platform_position()[1])
    d1, d2 = sag[0] - sag[1], sag[0] - sag[2]
    assert d1 > 0 and d2 == pytest.approx(2 * d1, rel=0.15)


def _y_after(sim, path):
    for p in path:
        sim.command([p, p])
        sim.solve_static()
    return sim.platform_position()[1]


def test_clearance_direction_memory_where_friction_holds_the_links():
    """Deployed, no load: load torque (~1.7 N m) < friction (2.5 N m): approaching 1150 us from
    below or above leaves the links on opposite faces of the play; the Y difference is the
    play mapped through dY/dtheta = (n l0 / 2) cos(theta) for both servos."""
    play = 0.04
    up = _y_after(make(["clearance"]), [1100, 1150])
    down = _y_after(make(["clearance"]), [1250, 1150])
    theta = K.pwm_to_angle(1150)
    expect = 0.5 * K.N_SEGMENTS * K.L0 * 2 * np.cos(theta) * play
    assert 0.5 * expect < abs(up - down) < 1.5 * expect
    # folded under 300 g the load beats the friction: the links rest on the loaded face
    eff = {"clearance": {}, "payload": {"mass_kg": 0.3}}
    up = _y_after(make(eff), [1700, 1650])
    down = _y_after(make(eff), [1550, 1650])
    assert abs(up - down) < 1e-4


def test_quantization_12bit_staircase():
    sim = make(["quantization"])
    step = 2 * np.pi / 4096
    ys, enc = [], []
    for p in np.arange(1400, 1421):  # 0.1 deg per PWM unit vs 0.088 deg per count
        sim.command([p, 1400])
        sim.solve_static()
        ys.append(sim.platform_position()[0])
        enc.append(sim.encoder_angles()[0])
    np.testing.assert_allclose(np.asarray(enc) / step, np.round(np.asarray(enc) / step),
                               atol=1e-6)
    assert np.all(np.abs(sim.target / step - np.round(sim.target / step)) < 1e-9)
    nominal = make(None)
    nominal.command([1400, 1400])
    nominal.solve_static()
    assert np.abs(nominal.encoder_angles()[0] - K.pwm_to_angle(1400)) < 5e-4  # droop only
    # 0.1 deg per PWM unit on a 0.088 deg grid: the shaft steps by one count or by two, so the
    # platform moves in an uneven staircase (uniform steps without quantization)
    counts = np.diff(np.round(np.asarray(enc) / step))
    assert set(np.abs(counts).astype(int)) == {1, 2}
    dx = np.abs(np.diff(ys))
    assert dx.max() > 1.7 * dx.min()
    ref = make(None)
    dx0 = []
    for p in (1400, 1401, 1402):
        ref.command([p, 1400])
        ref.solve_static()
        dx0.append(ref.platform_position()[0])
    assert np.ptp(np.diff(dx0)) < 0.05 * np.abs(np.diff(dx0)).mean()


def test_synth_is_deterministic_and_follows_the_protocol(tmp_path):
    effects = {"payload": {}, "clearance": {}, "quantization": {}}
    a, b, c = synth(12, 1, effects), synth(12, 1, effects), synth(12, 2, effects)
    np.testing.assert_array_equal(a.pos["platform"], b.pos["platform"])
    np.testing.assert_array_equal(a.channels["load_g"], b.channels["load_g"])
    assert not np.allclose(a.pos["platform"], c.pos["platform"])
    assert np.all((a.u >= K.PWM_MIN) & (a.u <= K.PWM_MAX))
    np.testing.assert_allclose(np.diff(a.t), 2.0)
    # six load blocks 0, 50, 100, 150, 200, 300 g, read by the gravity sensor (noise 0.5 g)
    np.testing.assert_allclose(a.channels["load_g"][::2], [0, 50, 100, 150, 200, 300], atol=3)
    assert a.meta["env"] == "ScissorDTPM-v0" and a.meta["units"]["load_g"] == "g"
    path = a.save(tmp_path / "log.csv")
    header = path.read_text().splitlines()[0].split(",")
    assert header[:3] == ["t_s", "u1", "u2"] and "load_g" in header
    m = synth(30, 0, sampling="manipulability")
    w = K.paper_manipulability(*K.pwm_to_angle(m.u.T))
    wu = K.paper_manipulability(*K.pwm_to_angle(synth(30, 0).u.T))
    assert np.median(w) < np.median(wu)  # more samples where manipulability is low
    with pytest.raises(ValueError):
        synth(0, 0)
