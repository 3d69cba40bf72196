"""HardwareBackend and the hardware env against an emulated rig whose poses come from the simulator."""

from __future__ import annotations

import signal
import time
import warnings

import gymnasium as gym
import numpy as np
import pytest

import softenvs  # noqa: F401  (registers the envs)
from softenvs.hw.backend import HardwareBackend
from softenvs.hw.errors import DeviceDisconnected, HardwareError, SensorMissing
from softenvs.hw.safety import ClampWarning, CommandError
from softenvs.logs import load_log
from softenvs.sim.simulator import Simulator

from .hw_helpers import wait_until

NOISE_M = 5e-5  # the emulated tracker's position noise (m, per axis)
ACTIONS = np.random.default_rng(7).uniform(0.0, 1.6, (4, 6))


def _pos(obs: np.ndarray, n_tips: int) -> np.ndarray:
    return np.stack([obs[7 * i: 7 * i + 3] for i in range(n_tips)])


def _quat(obs: np.ndarray, n_tips: int) -> np.ndarray:
    return np.stack([obs[7 * i + 3: 7 * i + 7] for i in range(n_tips)])


@pytest.fixture
def hw_env(emulated_rig):
    emu, rig = emulated_rig()
    env = gym.make("SoftPneumatic2Seg-v0", backend="hardware", rig=str(rig), settle_time=0.05)
    yield env, emu
    env.close()
    env.unwrapped.sim.close()


def test_hardware_env_has_the_simulator_envs_spaces_info_and_reset(hw_env):
    env, emu = hw_env
    sim_env = gym.make("SoftPneumatic2Seg-v0", settle_time=0.05, noise=False)
    assert env.action_space.shape == sim_env.action_space.shape  # the rig's 0-1.6 bar, not 0-1.8
    np.testing.assert_array_equal(env.action_space.low, np.zeros(6, np.float32))
    np.testing.assert_array_equal(env.action_space.high, np.full(6, 1.6, np.float32))
    assert env.observation_space == sim_env.observation_space
    time.sleep(0.3)  # the clock must restart at reset, not count from gym.make
    t_before = time.monotonic()
    obs, info = env.reset(seed=3)
    since_reset_call = time.monotonic() - t_before
    sobs, sinfo = sim_env.reset(seed=3)
    assert set(info) == set(sinfo)
    assert obs.shape == sobs.shape and env.observation_space.contains(obs)
    np.testing.assert_array_equal(obs[-3:], sobs[-3:])  # same goal for the same seed
    assert np.abs(_pos(obs, 2) - _pos(sobs, 2)).max() < 6 * NOISE_M  # at rest, as the simulator
    assert np.all(info["commanded_pressure_bar"] == 0) and np.all(info["applied_pressure_bar"] <= 0.02)
    assert info["effect_states"] == {} and 0 <= info["time_s"] <= since_reset_call
    assert env.unwrapped.sim.measurement.noise_m == 0.0
    assert emu.regulator.commands()[-1].verb in ("VENT", "STATUS", "PING")  # reset vented, SET nothing since
    assert emu.regulator.setpoints_mbar == (0,) * 6


def test_quasistatic_steps_return_the_simulated_poses_within_noise(hw_env):
    env, emu = hw_env
    sim_env = gym.make("SoftPneumatic2Seg-v0", settle_time=0.05, noise=False)
    env.reset(seed=0)
    sim_env.reset(seed=0)
    errs = []
    for a in ACTIONS:
        t0 = time.monotonic()
        obs, reward, term, trunc, info = env.step(a)
        took = time.monotonic() - t0
        sobs, sreward, *_ = sim_env.step(a)
        assert took >= 0.05  # the settle really waited
        assert not term and not trunc and set(info) >= {"reward_distance", "is_success", "time_s"}
        errs.append(_pos(obs, 2) - _pos(sobs, 2))
        np.testing.assert_allclose(_quat(obs, 2), _quat(sobs, 2), atol=2e-3)
        np.testing.assert_allclose(info["commanded_pressure_bar"], np.round(a, 3), atol=1e-9)
        np.testing.assert_allclose(info["applied_pressure_bar"], np.round(a, 3), atol=2e-3)  # measured
        assert reward == pytest.approx(sreward, abs=1e-3)
    errs = np.array(errs)
    moved = np.abs(_pos(obs, 2) - _pos(env.reset(seed=0)[0], 2)).max()
    assert moved > 1e-3  # the commands bent the robot (by mm), so the match is not trivial
    assert np.abs(errs).max() < 6 * NOISE_M
    assert 0.3 * NOISE_M < errs.std() < 2 * NOISE_M  # the tracker noise is there, and no more
    sets = emu.regulator.commands("SET")
    assert [c.values_bar for c in sets[:1]] == [tuple(np.round(ACTIONS[0], 3))]


def test_nominal_model_is_posed_at_the_measured_tips(hw_env):
    env, _ = hw_env
    env.reset(seed=0)
    env.step(np.array([0.0, 1.5, 0.0, 0.0, 0.0, 1.5]))
    sim = env.unwrapped.sim
    pos, _ = sim.tip_poses()
    d = sim.data
    base = sim.model.site("base_sensor").id
    Rb = d.site_xmat[base].reshape(3, 3)
    for i, name in enumerate(sim.robot.tip_sensor_names()):
        model_tip = Rb.T @ (d.site_xpos[sim.model.site(name).id] - d.site_xpos[base])
        assert np.linalg.norm(model_tip - pos[i]) < 3e-4
    assert sim.model_fit_rmse_mm < 0.3


def test_dynamic_mode_holds_the_command_for_the_period(emulated_rig):
    emu, rig = emulated_rig()
    env = gym.make("SoftPneumatic2Seg-v0", backend="hardware", rig=str(rig), step_mode="dynamic",
                   control_period=0.1)
    try:
        env.reset(seed=0)
        t0 = env.unwrapped.sim.t
        obs, *_, info = env.step(np.r_[1.2, 0, 0, 0, 0, 0])
        assert info["time_s"] - t0 >= 0.1
        assert emu.regulator.setpoints_mbar == (1200, 0, 0, 0, 0, 0)
        ref = Simulator(env.unwrapped.robot)
        ref.command([1.2, 0, 0, 0, 0, 0])
        assert np.abs(_pos(obs, 2) - ref.measure(noise=False)).max() < 6 * NOISE_M
    finally:
        env.unwrapped.sim.close()


def test_long_waits_keep_the_watchdogs_fed(emulated_rig):
    emu, rig = emulated_rig(regulator={"watchdog_s": 0.2}, emulate={"watchdog_ms": 300})
    with HardwareBackend.from_rig(rig) as hw:
        hw.reset()
        hw.command(np.full(6, 0.5))
        n_sets = len(emu.regulator.commands("SET"))
        hw.advance(1.0)  # 5x the host watchdog, 3x the firmware's
        assert hw.regulator.watchdog_trips == 0 and emu.regulator.watchdog_trips == 0
        assert emu.regulator.state == "RUN" and emu.regulator.setpoints_mbar == (500,) * 6
        assert len(emu.regulator.commands("SET")) - n_sets >= 4  # the setpoint was re-sent
        hw.solve_static()
        assert np.all(np.abs(hw.effective() - 0.5) < 2e-3)


def test_commands_beyond_the_rig_limits_are_clipped_and_bad_ones_refused(emulated_rig):
    emu, rig = emulated_rig()
    with HardwareBackend.from_rig(rig) as hw:
        with pytest.warns(ClampWarning):
            hw.command([1.8, 0, 0, 0, 0, 0])
        assert hw.commanded[0] == 1.6 and emu.regulator.setpoints_mbar[0] == 1600
        with pytest.raises(CommandError):
            hw.command([np.nan] * 6)
        assert emu.regulator.setpoints_mbar[0] == 1600  # a refused command sends nothing, vents nothing


def test_tracker_disconnect_mid_run_raises_clearly_and_vents(emulated_rig):
    emu, rig = emulated_rig()
    hw = HardwareBackend.from_rig(rig)
    try:
        hw.reset()
        hw.command(np.full(6, 0.8))
        emu.tracker.disconnect()
        with pytest.raises(HardwareError) as info:
            hw.solve_static()
        msg = str(info.value)
        assert emu.tracker.port in msg and "pressures vented" in msg and "\n" not in msg
        assert emu.regulator.setpoints_mbar == (0,) * 6 and emu.regulator.state == "VENTED"
        assert emu.regulator.commands()[-1].verb in ("VENT", "PING")
    finally:
        hw.close()  # the tracker is gone: only the regulator is vented and closed, without raising
    assert hw.closed and emu.regulator.commands()[-1].verb == "VENT"


def test_regulator_disconnect_mid_run_raises_clearly(emulated_rig):
    emu, rig = emulated_rig()
    hw = HardwareBackend.from_rig(rig)
    hw.reset()
    hw.command(np.full(6, 0.8))
    emu.regulator.disconnect()
    with pytest.raises(DeviceDisconnected) as info:
        hw.step_dynamic(np.full(6, 0.9), 0.05)
    msg = str(info.value)
    assert emu.regulator.port in msg and "firmware watchdog vents" in msg
    with pytest.raises(HardwareError):
        hw.command(np.zeros(6))  # stays failed: no silent recovery


def test_missing_tracker_sensor_raises_and_vents(emulated_rig):
    emu, rig = emulated_rig()
    with HardwareBackend.from_rig(rig) as hw:
        hw.reset()
        hw.command(np.full(6, 0.4))
        emu.tracker.inject(missing={"0A"})
        before = hw.tip_poses()[0]
        with pytest.raises(SensorMissing, match=r"0A \(distal_tip\) is MISSING") as info:
            hw.solve_static()
        assert "4 consecutive frame" in str(info.value) and "pressures vented" in str(info.value)
        assert emu.regulator.setpoints_mbar == (0,) * 6
        np.testing.assert_array_equal(hw.tip_poses()[0], before)  # nothing half-updated
        emu.tracker.inject(missing=set())
        hw.reset()  # usable again once the sensor is back
        hw.solve_static()


def test_sensor_not_plugged_in_fails_at_open(emulated_rig, tmp_path):
    emu, rig = emulated_rig()
    text = rig.read_text().replace("distal_tip: 0A", "distal_tip: 0D")
    bad = tmp_path / "bad-handle.yaml"
    bad.write_text(text)
    with pytest.raises(SensorMissing, match=r"0D \(distal_tip\).*not plugged in"):
        HardwareBackend.from_rig(bad)
    assert emu.regulator.state == "VENTED" and emu.regulator.commands()[-1].verb == "VENT"


def test_frozen_tracker_frames_are_refused_as_stale(emulated_rig):
    emu, rig = emulated_rig(tracker={"stale_after_s": 0.1})
    with HardwareBackend.from_rig(rig) as hw:
        hw.solve_static()
        emu.tracker.frame_rate_hz = 0.0  # the frame counter stops: the tracker no longer measures
        hw.solve_static()
        time.sleep(0.15)
        with pytest.raises(SensorMissing, match="has not advanced"):
            hw.solve_static()


def test_ctrl_c_during_a_hold_vents(emulated_rig):
    emu, rig = emulated_rig()
    with HardwareBackend.from_rig(rig) as hw:
        hw.reset()
        hw.command(np.full(6, 1.0))

        def interrupt(signum, frame):
            raise KeyboardInterrupt

        old = signal.signal(signal.SIGALRM, interrupt)
        try:
            signal.setitimer(signal.ITIMER_REAL, 0.15)
            with pytest.raises(KeyboardInterrupt):
                hw.advance(5.0)
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, old)
        assert emu.regulator.setpoints_mbar == (0,) * 6 and emu.regulator.state == "VENTED"


def test_rig_record_logs_every_sample(emulated_rig, tmp_path):
    log_path = tmp_path / "run.csv"
    emu, rig = emulated_rig(record={"path": str(log_path), "sample_period_s": 0.05})
    env = gym.make("SoftPneumatic2Seg-v0", backend="hardware", rig=str(rig), settle_time=0.12)
    hw = env.unwrapped.sim
    observed = []
    try:
        obs, _ = env.reset(seed=1)
        observed.append(obs)
        for a in ACTIONS[:2]:
            observed.append(env.step(a)[0])
    finally:
        hw.close()
    log = load_log(log_path)
    assert log.roles == ["proximal_tip", "distal_tip"] and log.meta["env"] == "SoftPneumatic2Seg-v0"
    assert log.meta["recorder"]["complete"] and log.meta["sensor_roles"]["distal_tip"] == "0A"
    # reset sample + the env's reading, then per step 2 samples during the 0.12 s settle + the reading
    assert len(log) == 2 + 2 * 3
    assert np.all(np.diff(log.t) > 0)
    for k, obs in zip([1, 4, 7], observed):  # the readings the env returned are rows of the log
        np.testing.assert_allclose(log.positions()[k], _pos(obs, 2) * 1e3, atol=1e-6)
    np.testing.assert_allclose(log.u[2:5], np.tile(np.round(ACTIONS[0], 3), (3, 1)), atol=1e-9)
    assert np.all(log.u[:2] == 0)


def test_one_segment_rig_without_base_sensor_reports_the_generator_frame(emulated_rig):
    emu, rig = emulated_rig(1, base=None, emulate={"base_position_mm": [10.0, -20.0, -150.0],
                                                  "base_quat_wxyz": [1.0, 0.0, 0.0, 0.0]})
    env = gym.make("SoftPneumatic1Seg-v0", backend="hardware", rig=str(rig), settle_time=0.05)
    try:
        env.reset(seed=0)
        obs, *_ = env.step(np.array([0.9, 0.0, 0.3]))
        ref = Simulator(env.unwrapped.robot)
        ref.command([0.9, 0.0, 0.3])
        expected = ref.measure(noise=False)[0] + np.array([10.0, -20.0, -150.0]) * 1e-3
        assert np.abs(obs[:3] - expected).max() < 6 * NOISE_M
    finally:
        env.unwrapped.sim.close()


def test_closed_backend_refuses_calls_and_vented_on_close(emulated_rig):
    emu, rig = emulated_rig()
    hw = HardwareBackend.from_rig(rig)
    hw.command(np.full(6, 0.3))
    hw.close()
    assert emu.regulator.setpoints_mbar == (0,) * 6
    assert wait_until(lambda: not emu.tracker.tracking, 1.0)
    with pytest.raises(HardwareError, match="closed"):
        hw.solve_static()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        hw.close()  # idempotent


def test_reset_waits_for_the_pressures_and_the_tips_to_come_to_rest(emulated_rig):
    emu, rig = emulated_rig(emulate={"tau_s": 0.15},
                            settle={"still_tolerance_mm": 0.3, "still_interval_s": 0.05, "vent_tolerance_bar": 0.01})
    with HardwareBackend.from_rig(rig) as hw:
        hw.reset()
        rest = hw.tip_poses()[0]
        hw.command([0.0, 1.6, 0.0, 0.0, 0.0, 1.6])
        hw.advance(0.6)
        hw.solve_static()
        assert np.abs(hw.tip_poses()[0] - rest).max() > 2e-3
        t0 = time.monotonic()
        hw.reset()
        took = time.monotonic() - t0
        assert took > 0.15 * np.log(1.6 / 0.01) * 0.9  # vented down to 10 mbar through the 0.15 s lag
        assert np.all(hw.effective() <= 0.01)
        assert np.abs(hw.tip_poses()[0] - rest).max() < 6 * NOISE_M + 3e-4


def test_reset_warns_when_the_tips_never_come_to_rest(emulated_rig):
    emu, rig = emulated_rig(settle={"still_tolerance_mm": 1e-4, "still_interval_s": 0.03, "still_timeout_s": 0.2})
    with HardwareBackend.from_rig(rig) as hw:
        with pytest.warns(RuntimeWarning, match="tips still moving"):
            hw.reset()  # the tracker noise alone exceeds 0.1 um


def test_reset_raises_when_the_regulators_do_not_exhaust(emulated_rig):
    from softenvs.hw.errors import NotAtRest

    emu, rig = emulated_rig(emulate={"tau_s": 5.0}, settle={"vent_timeout_s": 0.1})
    with HardwareBackend.from_rig(rig) as hw:
        hw.command(np.full(6, 1.6))
        hw.advance(0.4)  # about 0.13 bar builds up through the 5 s lag
        with pytest.raises(NotAtRest, match=r"still at 0\.1\d\d bar .* after venting"):
            hw.reset()
        assert emu.regulator.setpoints_mbar == (0,) * 6
