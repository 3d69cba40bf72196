"""Seed 003's trunk rig: 16-line manifold (pty), OptiTrack frames + DAQ voltages (NatNet on loopback UDP),
the TrunkArm-v0 env on it, its limits on the wire, and its faults. Real drivers against the emulators."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from softenvs.hw.errors import DeviceTimeout, HardwareError, RigError, SensorMissing
from softenvs.hw.safety import ClampWarning, CommandError
from softenvs.hw.trunk import Manifold, TrunkEmulatedRig, TrunkHardwareBackend, load_trunk_rig, make_trunk_env

from .hw_helpers import wait_until

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "hw_bridge" / "rigs" / "truby2020.yaml"
LINES = [3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14]  # lines 1, 2, 15, 16 unused: not the trivial mapping
TILT = [0.9553, 0.1773, 0.2364, 0.0]  # Motive's frame differs from {S_0}: the bridge must undo it


def _doc(**overrides) -> dict:
    doc = yaml.safe_load(SHIPPED.read_text())
    doc["manifold"].update({"chamber_lines": LINES, "timeout_s": 1.0, "watchdog_s": 1.0})
    doc["mocap"].update({"timeout_s": 0.3, "missing_retries": 2})
    doc["settle"] = {"rest_s": 0.0, "hold_s": 0.05, "vent_timeout_s": 2.0}
    doc["emulate"].update({"tau_s": 0.005, "base_quat_wxyz": TILT, "base_position_m": [0.3, 1.1, -0.2]})
    for key, value in overrides.items():
        doc[key] = {**doc.get(key, {}), **value} if isinstance(value, dict) else value
    return doc


@pytest.fixture
def trunk_rig(tmp_path):
    started = []

    def make(**overrides):
        src = tmp_path / f"trunk{len(started)}.yaml"
        src.write_text(yaml.safe_dump(_doc(**overrides)))
        emu = TrunkEmulatedRig(src).start()
        started.append(emu)
        return emu, emu.write_rig(tmp_path / f"trunk{len(started) - 1}-emulated.yaml")

    yield make
    for emu in started:
        emu.stop()


def test_shipped_rig_loads_and_bad_rigs_fail_in_one_line(tmp_path):
    rig = load_trunk_rig(SHIPPED)
    assert rig.manifold.lines == 16 and rig.manifold.max_kpa == (120.0,) * 12 and rig.mocap.frames == (2, 3, 4)
    assert rig.line_limits().max_mbar == (1200,) * 12 + (1,) * 4
    for bad, key in [({"manifold": {"chamber_lines": [1] * 12}}, "manifold.chamber_lines"),
                     ({"manifold": {"chamber_lines": list(range(1, 12)) + [17]}}, "manifold.chamber_lines"),
                     ({"manifold": {"max_kpa": 2000}}, "manifold"),
                     ({"mocap": {"frames": [1, 2, 3]}}, "mocap.base"),
                     ({"daq": {"channels": [0] * 12}}, "daq.channels"),
                     ({"emulate": {"firmware_max_kpa": 100}}, "emulate.firmware_max_kpa"),
                     ({"manifold": {"valves": 3}}, "manifold")]:
        p = tmp_path / "bad.yaml"
        p.write_text(yaml.safe_dump(_doc(**bad)))
        with pytest.raises(RigError) as err:
            load_trunk_rig(p)
        msg = str(err.value)
        assert "\n" not in msg and str(p) in msg and f"{key}" in msg, msg


def test_trunk_env_on_the_emulated_rig_matches_the_simulator(trunk_rig):
    from softenvs.robots.trunk_arm import spec
    from softenvs.robots.trunk_arm.sim import TrunkSimulator

    emu, rig = trunk_rig()
    env = make_trunk_env(rig, settle_time=0.2)
    try:
        obs0, info0 = env.reset(seed=0)
        a = np.zeros(12, np.float32)
        a[[0, 5, 10]] = [120.0, 60.0, 90.0]
        obs, reward, term, trunc, info = env.step(a)
    finally:
        env.unwrapped.sim.close()
    sim = TrunkSimulator(spec.RobotSpec())
    sim.reset()
    sim.command(a.astype(float))
    sim.solve_static()
    pos, rot = sim.tip_poses()
    got = obs[:21].reshape(3, 7)
    assert np.allclose(got[:, :3], pos, atol=1e-3)  # mocap noise 0.1 mm, 0.1 kPa rounding of the lag
    assert np.linalg.norm(pos[2] - obs0[14:17]) > 0.02  # the step moved the tip: not a stale frame
    q = np.zeros(4)
    import mujoco

    mujoco.mju_mat2Quat(q, rot[2].reshape(-1))
    assert min(np.linalg.norm(got[2, 3:] - q), np.linalg.norm(got[2, 3:] + q)) < 2e-3
    assert np.allclose(obs[21:33], sim.voltages(), atol=0.01)  # DAQ noise 2 mV, averaged over 10 samples
    assert np.allclose(info["commanded_pressure_kpa"], a) and np.allclose(info["applied_pressure_kpa"], a, atol=1.0)
    assert np.allclose(info["configuration_m"], sim.configuration(), atol=2e-3)
    assert np.allclose(info["strip_length_m"], sim.strip_lengths(), atol=2e-4)
    sets = emu.regulator.commands("SET")
    assert sets and all(len(c.values_mbar) == 16 for c in sets)
    line_mbar = np.array(sets[-1].values_mbar)
    assert np.array_equal(line_mbar[np.array(LINES) - 1], np.rint(a * 10).astype(int))
    assert line_mbar[[0, 1, 14, 15]].tolist() == [0, 0, 0, 0]
    assert emu.regulator.received[-1].verb == "VENT"  # close vented


good = st.one_of(st.floats(-500, 500), st.floats(-1e308, 1e308), st.integers(-1000, 1000), st.sampled_from([0.0, 120.0]))
anything = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.none(), st.booleans(), st.text(max_size=3),
                     st.complex_numbers(), st.integers(-(10**400), 10**400))
inputs = st.one_of(st.lists(good, min_size=12, max_size=12), st.lists(good, min_size=12, max_size=12),
                   st.lists(good | anything, min_size=12, max_size=12), st.lists(good, max_size=20),
                   hnp.arrays(st.sampled_from([np.float64, np.float32, np.int16, np.complex64, np.bool_]),
                              st.sampled_from([(12,), (12,), (11,), (16,), (3, 4), ()])),
                   anything)


def test_property_no_out_of_limit_command_reaches_the_manifold(trunk_rig):
    """Random inputs (NaN, inf, out of range, wrong length/type) through the real Manifold: every SET the
    emulator received has 16 lines, the chambers' within 0..1200 mbar (0..120 kPa), the unused ones 0."""
    emu, rig_path = trunk_rig()
    rig = load_trunk_rig(rig_path)
    m = Manifold(rig)
    counts = {"sent": 0, "refused": 0}
    try:
        @settings(max_examples=250, deadline=None, suppress_health_check=list(HealthCheck))
        @given(u=inputs)
        def run(u):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ClampWarning)
                try:
                    sent = m.set_kpa(u)
                except CommandError:
                    counts["refused"] += 1
                    return
            counts["sent"] += 1
            assert np.all((sent >= 0.0) & (sent <= 120.0))

        run()
    finally:
        m.close()
    assert counts["sent"] > 30 and counts["refused"] > 30, counts
    sets = emu.regulator.commands("SET")
    assert len(sets) == counts["sent"]  # a refused command sent nothing
    idx = np.array(LINES) - 1
    unused = np.setdiff1d(np.arange(16), idx)
    for c in sets:
        v = np.array(c.values_mbar)
        assert v.size == 16 and np.all((v[idx] >= 0) & (v[idx] <= 1200)) and np.all(v[unused] == 0), c.raw
    assert all(c.error is None for c in emu.regulator.received)


def test_clamp_warning_is_in_kpa(trunk_rig):
    emu, rig_path = trunk_rig()
    m = Manifold(load_trunk_rig(rig_path))
    try:
        with pytest.warns(ClampWarning, match=r"\(kPa\): ch1 150->120"):
            sent = m.set_kpa([150.0] + [0.0] * 11)
    finally:
        m.close()
    assert sent[0] == 120.0 and emu.regulator.commands("SET")[-1].values_mbar[LINES[0] - 1] == 1200


def _vented_after(emu, n_before: int) -> bool:
    return any(c.verb == "VENT" for c in emu.regulator.commands()[n_before:])


def test_lost_rigid_body_raises_and_vents(trunk_rig):
    emu, rig = trunk_rig()
    with TrunkHardwareBackend.from_rig(rig) as hw:
        hw.reset()
        hw.command(np.full(12, 50.0))
        n = len(emu.regulator.commands())
        emu.mocap.inject(untracked={3})
        with pytest.raises(SensorMissing, match=r"rigid body 3 \(S2\) not tracked.*pressures vented"):
            for _ in range(2):  # one frame sent before the switch may be queued
                hw.solve_static()
        assert _vented_after(emu, n)
        emu.mocap.inject(untracked=set())
        hw.solve_static()  # tracking back: readings resume
        assert np.all(np.isfinite(hw.tip_poses()[0]))


def test_missing_daq_device_and_out_of_range_voltage(trunk_rig):
    emu, rig = trunk_rig()
    doc = yaml.safe_load(Path(rig).read_text())
    doc["daq"]["device"] = 9  # the emulator streams the DAQ as device 1
    wrong = Path(rig).with_name("wrong-device.yaml")
    wrong.write_text(yaml.safe_dump(doc))
    with pytest.raises(SensorMissing, match=r"DAQ device 9 absent .*devices: \[1\]"):
        TrunkHardwareBackend.from_rig(wrong)
    assert emu.regulator.received[-1].verb == "VENT"  # the failed open left the manifold vented
    with TrunkHardwareBackend.from_rig(rig) as hw:
        hw.command(np.full(12, 30.0))
        bad = np.full((12, 10), 4.0)
        bad[7] = 11.0  # beyond the USB-6212's +-10 V: not a reading
        emu.mocap.inject(devices={1: bad})
        with pytest.raises(HardwareError, match=r"DAQ channel 7 \(strip 8\) reads 11 V .*pressures vented"):
            for _ in range(2):
                hw.solve_static()


def test_mocap_stream_stops_raises_timeout_and_vents(trunk_rig):
    emu, rig = trunk_rig()
    with TrunkHardwareBackend.from_rig(rig) as hw:
        hw.command(np.full(12, 30.0))
        n = len(emu.regulator.commands())
        emu.mocap.disconnect()
        with pytest.raises(DeviceTimeout, match="no new frame.*pressures vented"):
            for _ in range(2):
                hw.solve_static()
        assert _vented_after(emu, n)


def test_manifold_garbled_reply_retried_timeout_and_disconnect(trunk_rig):
    emu, rig = trunk_rig(manifold={"timeout_s": 0.1, "retries": 2})
    with TrunkHardwareBackend.from_rig(rig) as hw:
        emu.regulator.inject(garble_replies=1, bad_crc_replies=1)
        hw.command(np.full(12, 40.0))  # two bad replies, retried
        assert emu.regulator.setpoints_mbar[LINES[0] - 1] == 400
        emu.regulator.inject(drop_replies=100)
        with pytest.raises(DeviceTimeout, match="no reply .* to SET"):
            hw.command(np.full(12, 20.0))
        emu.regulator.inject(drop_replies=0)
        emu.regulator.disconnect()
        with pytest.raises(HardwareError, match="VENT FAILED|manifold closed"):
            hw.command(np.full(12, 10.0))
        with pytest.raises(HardwareError):
            hw.close()


def test_host_watchdog_vents_a_stalled_loop_and_is_not_silently_rearmed(trunk_rig):
    import time

    emu, rig = trunk_rig(manifold={"watchdog_s": 0.3})
    with TrunkHardwareBackend.from_rig(rig) as hw:
        hw.command(np.full(12, 80.0))
        hw.advance(0.5)  # waiting keeps the setpoint alive past the watchdog
        assert emu.regulator.setpoints_mbar[LINES[0] - 1] == 800
        time.sleep(0.5)  # a stalled control loop: nothing sent for longer than watchdog_s
        assert wait_until(lambda: emu.regulator.setpoints_mbar[LINES[0] - 1] == 0, 1.0)
        with pytest.raises(HardwareError, match="host watchdog vented between calls"):
            hw.advance(0.05)
        assert emu.regulator.setpoints_mbar[LINES[0] - 1] == 0  # not re-pressurised
        hw.command(np.full(12, 10.0))  # an explicit command re-arms
        assert emu.regulator.setpoints_mbar[LINES[0] - 1] == 100


def test_emulate_cli_serves_a_trunk_rig(tmp_path):
    src = tmp_path / "trunk.yaml"
    src.write_text(yaml.safe_dump(_doc()))
    rig, received = tmp_path / "trunk-emu.yaml", tmp_path / "rx.jsonl"
    proc = subprocess.Popen([sys.executable, "-m", "softenvs.hw.cli", "emulate", str(src), "--write-rig", str(rig),
                             "--log-received", str(received), "--duration", "30"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert wait_until(rig.exists, timeout_s=20.0), proc.stderr.read() if proc.poll() is not None else "no rig"
        with TrunkHardwareBackend.from_rig(rig) as hw:
            hw.command(np.r_[120.0, np.zeros(11)])
            hw.advance(0.1)
            hw.solve_static()
            pos = hw.tip_poses()[0]
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "emulating rig truby2020: manifold on" in out and "NatNet served" in out
    assert pos[0, 0] < -0.02  # actuator 1 bends S1 towards -x
    recs = [json.loads(line) for line in received.read_text().splitlines()]
    sets = [r for r in recs if r["verb"] == "SET"]
    assert recs and all(r["device"] == "manifold" for r in recs)
    assert sets[0]["values_kpa"][LINES[0] - 1] == 120.0 and recs[-1]["verb"] == "VENT"
