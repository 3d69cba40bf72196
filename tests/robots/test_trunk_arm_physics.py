"""TrunkArm-v0 physics against seed 003: kinematics round trip, bending directions, extension,
the swing after steps, and the kirigami strips' characteristic curves (Fig. 6-7).

Magnitudes are checked within a factor of two of the seed where it gives numbers (sensor turn
point 80-100 kPa); the rest are qualitative assertions of its plots."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import softenvs  # noqa: F401
from softenvs.robots.trunk_arm import configuration as C
from softenvs.robots.trunk_arm import spec as tspec
from softenvs.robots.trunk_arm.sim import TrunkSimulator
from softenvs.robots.trunk_arm.synth import synth

ID = "TrunkArm-v0"


def _set_cc(sim, qs):
    """Put the chain in the discretised constant-curvature shape of qs (each node takes 1/n of
    the bend about the axis (Dy, -Dx)/|D| and 1/n of delta_L)."""
    m, d, r = sim.model, sim.data, sim.robot
    n = r.n_links
    d.qpos[:] = 0.0
    for s, q in enumerate(qs):
        th = np.hypot(q[0], q[1]) / r.d[s]
        ax = np.array([q[1], -q[0]]) / max(np.hypot(q[0], q[1]), 1e-300)
        for k in range(n):
            d.qpos[m.joint(f"seg{s + 1}_bx{k + 1}").qposadr[0]] = th / n * ax[0]
            d.qpos[m.joint(f"seg{s + 1}_by{k + 1}").qposadr[0]] = th / n * ax[1]
            d.qpos[m.joint(f"seg{s + 1}_ext{k + 1}").qposadr[0]] = q[2] / n
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)  # kinematics, tendons and sensors


def test_algorithm1_round_trip_on_the_simulators_kinematics():
    """q -> MuJoCo chain in that shape -> its frame sites -> Algorithm 1 -> q, converging as the
    chain is refined (the x-then-y hinge pairs only approximate a rotation about the bending
    axis, an error that falls about as 1/n_links)."""
    q = np.array([[6.0e-3, -3.0e-3, 4.0e-3], [-8.0e-3, 2.0e-3, 8.0e-3], [1.0e-3, 9.0e-3, 2.0e-3]])
    errs = []
    for n_links in (4, 16):
        robot = tspec.RobotSpec(n_links=n_links)
        sim = TrunkSimulator(robot)
        _set_cc(sim, q)
        T = sim.frame_poses()  # MuJoCo's sites of {S_i}, as the framepos sensors report them
        np.testing.assert_allclose(T[:, :3, 3], [sim.data.sensor(f"seg{i + 1}_tip_pos").data
                                                 for i in range(3)], atol=1e-12)
        q_est = sim.configuration()
        # eq. (1)-(2) put the frames back where the simulator has them
        fk = C.forward_kinematics(q_est, robot.L0, robot.d)[:, :3, 3]
        # the strips are the paper's lines L_j: the Section II-B combinations give q too
        q_len = C.configuration_from_lengths(sim.strip_lengths().reshape(3, 4), robot.L0)
        errs.append([np.abs(q_est - q).max(), np.abs(fk - T[:, :3, 3]).max(),
                     np.abs(q_len - q).max()])
    errs = np.array(errs)
    assert np.all(errs[0] < [0.3e-3, 1.0e-3, 0.5e-3]), errs[0]  # m, at the default 4 links
    assert np.all(errs[1] < 0.5 * errs[0]), errs


def test_inflation_bends_along_minus_x_minus_y_plus_x_plus_y_and_lengthens():
    sim = TrunkSimulator(tspec.RobotSpec())
    sign = [(-1, 0), (0, -1), (1, 0), (0, 1)]  # bending direction in {S_2} (Section IV-A)
    for j in range(4):
        sim.reset()
        u = np.zeros(12)
        u[8 + j] = 120.0
        sim.command(u)
        sim.solve_static()
        q3 = sim.configuration()[2]
        bend = -q3[:2] / np.hypot(*q3[:2])  # the segment bends towards -(Dx, Dy)
        np.testing.assert_allclose(bend, sign[j], atol=1e-6)
        assert q3[2] > 0  # delta_L3 > 0 during bending
        ang = np.degrees(C.bending_angle(q3, sim.robot.d[2]))
        assert 45 < ang < 180, ang  # Fig. 6(a): a large visible bend of S3 at 120 kPa


def test_extension_sequence_lengthens_only_the_inflated_segment():
    sim = TrunkSimulator(tspec.RobotSpec())
    sim.command(np.r_[np.full(4, 50.0), np.zeros(8)])
    sim.solve_static()
    q = sim.configuration()
    assert q[0, 2] > 3e-3  # several mm of extension at 4 x 50 kPa
    assert np.abs(q[0, :2]).max() < 1e-6  # symmetric: no bend
    assert np.abs(q[1:, 2]).max() < 0.05 * q[0, 2]


def test_dynamic_step_equal_to_settle_time_matches_quasistatic():
    a = np.zeros(12, np.float32)
    a[[1, 5, 9]] = 100.0
    qs = gym.make(ID, noise=False).unwrapped
    dy = gym.make(ID, noise=False, step_mode="dynamic", control_period=2.0).unwrapped
    rest, _ = qs.reset(seed=0)
    dy.reset(seed=0)
    o1, o2 = qs.step(a)[0], dy.step(a)[0]
    assert np.linalg.norm(o1[14:17] - rest[14:17]) > 0.05  # the tip moved > 50 mm
    for i in range(3):
        assert np.linalg.norm(o1[7 * i:7 * i + 3] - o2[7 * i:7 * i + 3]) < 0.5e-3  # m
    assert np.abs(o1[21:33] - o2[21:33]).max() < 5e-3  # V


def _swing(effects=None, n=120):
    env = gym.make(ID, noise=False, step_mode="dynamic", effects=effects).unwrapped
    env.reset(seed=0)
    a = np.zeros(12, np.float32)
    a[[0, 4, 8]] = 100.0  # inflation step, actuator 1 of every segment
    return np.array([env.step(a)[0][[0, 14]] for _ in range(n)])  # x of S1 and S3, m


def _crossings(x, tol):
    dev = x - x[-1]
    s = np.sign(dev[np.abs(dev) > tol])
    return int(np.sum(s[1:] != s[:-1]))


def test_dynamic_mode_swings_after_a_step_and_the_dynamics_effect_swings_longer():
    nom = _swing()
    low = _swing(effects={"dynamics": {"damping_scale": 0.25}})
    x = nom[:, 1]
    assert np.min(x) < x[-1] - 1e-3  # overshoot of the S3 end by more than 1 mm
    assert _crossings(x, 2e-4) >= 2  # it swings back and forth
    assert abs(x[-1] - x[-2]) < 1e-4  # and settles within 6 s
    xl = low[:, 1]
    assert _crossings(xl, 2e-4) > _crossings(x, 2e-4)
    assert np.ptp(xl[40:]) > 3 * np.ptp(x[40:])  # still swinging 2 s after the step


def test_dynamics_effect_makes_quasistatic_measurements_not_static():
    base = synth(2, 0, motif="step")
    dyn = synth(2, 0, effects=["dynamics"], motif="step")
    x0, x1 = base.pos["seg3_tip"][:30, 0], dyn.pos["seg3_tip"][:30, 0]
    assert np.std(x0[1:]) < 0.5  # mm: the nominal hold is static up to the 0.1 mm noise
    assert np.std(x1[1:10]) > 3.0  # the swinging arm moves mm within the hold
    assert abs(np.mean(x1[20:30]) - np.mean(x0[20:30])) < 1.0  # and settles to the same pose


def test_sensors_follow_the_seeds_characteristic_curves():
    nom = synth(25, 0, motif="sweep")  # S3 actuator 1: 0 -> 120 -> 0 kPa
    eff = synth(25, 0, effects=["sensor_nonlinearity"], motif="sweep")
    for log in (nom, eff):
        last = np.r_[np.any(np.diff(log.u, axis=0) != 0, axis=1), True]
        p, V = log.u[last, 8], log.voltage[last]
        # opposing strip (over actuator 3) is compressed: R falls, Delta V > 0
        assert V[12, 10] - V[0, 10] > 0.3
    # nominal: monotonic fall of V over the inflated actuator
    last = np.r_[np.any(np.diff(nom.u, axis=0) != 0, axis=1), True]
    Vn = nom.voltage[last, 8]
    assert np.all(np.diff(Vn[:13]) < 0.01)
    # with the effect: V falls, then turns back up between 60 and 115 kPa (seed: 80-100 kPa)
    last = np.r_[np.any(np.diff(eff.u, axis=0) != 0, axis=1), True]
    p, Ve = eff.u[last, 8], eff.voltage[last, 8]
    k = int(np.argmin(Ve[:13]))
    assert 60 <= p[k] <= 115 and Ve[12] - Ve[k] > 0.02
    # hysteresis: at the same pressure, loading and unloading readings differ (Fig. 6(b))
    Vo = eff.voltage[last, 10]  # the compressed strip, where the law is steep
    for v in (Ve, Vo):
        load, unload = v[1:12], v[13:24][::-1]
        assert np.mean(np.abs(load - unload)) > 0.01
    # relaxation at rest after the sweep (Fig. 7(a)): the strip keeps changing while still
    hold = synth(2, 0, effects=["sensor_nonlinearity"], motif="extension")
    v = hold.voltage[:30, 0]
    assert abs(v[29] - v[1]) > 0.02 and abs(v[29] - v[27]) < abs(v[3] - v[1])
    # and the pose stays where the nominal model puts it: the effect lives in sensor space
    np.testing.assert_allclose(eff.positions(), nom.positions(), atol=1.0)
