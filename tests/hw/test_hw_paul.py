"""Seed 001's PAUL: PV1 valve controller (pty) and CT1 camera tracker (UDP) against emulators driven by
PaulSimulator; the env on the rig, valve limits on the wire, faults."""

from __future__ import annotations

import json
import time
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

from softenvs.hw.errors import DeviceDisconnected, DeviceMismatch, DeviceProtocolError, DeviceTimeout, EStopLatched, \
    RigError, SensorMissing
from softenvs.hw.paul import PaulEmulatedRig, PaulHardwareBackend, PaulValves, load_paul_rig, make_paul_env
from softenvs.hw.safety import ClampWarning, CommandError

from .hw_helpers import wait_until

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "hw_bridge" / "rigs" / "paul2024.yaml"


def _doc(**overrides) -> dict:
    doc = yaml.safe_load(SHIPPED.read_text())
    doc["valves"].update({"timeout_s": 1.0})
    doc["camera"].update({"timeout_s": 0.2, "missing_retries": 2})
    doc["settle"]["rest_s"] = 0.0
    for key, value in overrides.items():
        doc[key] = {**doc.get(key, {}), **value} if isinstance(value, dict) else value
    return doc


@pytest.fixture
def paul_rig(tmp_path):
    started = []

    def make(**overrides):
        src = tmp_path / f"paul{len(started)}.yaml"
        src.write_text(yaml.safe_dump(_doc(**overrides)))
        emu = PaulEmulatedRig(src).start()
        started.append(emu)
        return emu, emu.write_rig(tmp_path / f"paul{len(started) - 1}-emulated.yaml")

    yield make
    for emu in started:
        emu.stop()


def test_rig_files(tmp_path):
    rig = load_paul_rig(SHIPPED)
    assert rig.max_inflate_ms == 1000 and rig.camera_port == 9870
    for bad, key in [({"valves": {"max_inflate_ms": 1500}}, "valves.max_inflate_ms"),
                     ({"emulate": {"firmware_max_ms": 500}}, "emulate.firmware_max_ms"),
                     ({"camera": {"fps": 3}}, "camera"), ({"env": "TrunkArm-v0"}, "rig.env")]:
        p = tmp_path / "bad.yaml"
        p.write_text(yaml.safe_dump(_doc(**bad)))
        with pytest.raises(RigError) as err:
            load_paul_rig(p)
        assert "\n" not in str(err.value) and key in str(err.value), str(err.value)


def test_env_on_the_emulated_rig_matches_the_simulator(paul_rig):
    from softenvs.robots.paul_segment import spec
    from softenvs.robots.paul_segment.sim import PaulSimulator

    emu, rig = paul_rig(emulate={"firmware_max_ms": 1000})
    env = make_paul_env(rig, settle_time=1.0)
    try:
        obs0, _ = env.reset(seed=0)
        obs, reward, term, trunc, info = env.step(np.array([400.0, 0.0, 150.0], np.float32))
    finally:
        env.unwrapped.sim.close()
    sim = PaulSimulator(spec.RobotSpec())
    sim.reset()
    sim.command(np.array([400.0, 0.0, 150.0]))
    sim.settle(1.0)
    assert np.allclose(obs[:3], sim.read_sensors(noise=False), atol=0.02)  # INA noise 5 mV
    assert np.allclose(obs[3:6], sim.tip_poses()[0][0], atol=2.5e-3)  # camera noise 0.5 mm per axis
    assert np.linalg.norm(obs[3:6] - obs0[3:6]) > 5e-3  # the pulse moved the tip
    assert np.allclose(info["commanded_valve_time_ms"], [400, 0, 150])
    assert np.all(np.isnan(info["applied_pressure_bar"]))  # no pressure sensors on the rig: NaN, not a guess
    verbs = [c.verb for c in emu.valves.commands()]
    assert verbs[0] == "PING" and "VENT" in verbs[:3] and verbs[-1] == "VENT"  # open, reset and close vent
    assert [c.values_ms for c in emu.valves.commands("PULSE")] == [(400, 0, 150)]


inputs = st.one_of(
    st.lists(st.one_of(st.floats(-5000, 5000), st.integers(-3000, 3000), st.floats(allow_nan=True, allow_infinity=True)),
             min_size=3, max_size=3),
    st.lists(st.floats(-1e308, 1e308), min_size=3, max_size=3),
    st.lists(st.floats(-2000, 2000), min_size=0, max_size=6),
    hnp.arrays(st.sampled_from([np.float64, np.float32, np.int8, np.int64, np.complex128, np.bool_]),
               st.sampled_from([(3,), (3,), (2,), (4,), (3, 1), ()])),
    st.one_of(st.none(), st.text(max_size=3), st.integers(), st.floats(), st.binary(max_size=3)),
    st.lists(st.one_of(st.none(), st.text(max_size=2), st.complex_numbers(), st.integers(-(10**400), 10**400)),
             min_size=3, max_size=3),
)


def test_property_no_out_of_limit_valve_time_reaches_the_controller(paul_rig):
    """Random inputs through the real PV1 driver; the rig allows [-800, 600] ms, the firmware 1000 ms,
    so the bridge alone keeps every PULSE the emulator received inside the rig's limits."""
    emu, rig = paul_rig(valves={"max_inflate_ms": 600, "max_exhaust_ms": 800})
    valves = PaulValves(load_paul_rig(rig))
    counts = {"sent": 0, "refused": 0}
    try:
        @settings(max_examples=300, deadline=None, suppress_health_check=list(HealthCheck))
        @given(u=inputs)
        def run(u):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ClampWarning)
                try:
                    sent = valves.pulse(u)
                except CommandError as exc:
                    assert "\n" not in str(exc) and " bar" not in str(exc)
                    counts["refused"] += 1
                    return
            counts["sent"] += 1
            assert all(-800 <= s <= 600 for s in sent)

        run()
    finally:
        valves.close()
    assert counts["sent"] > 40 and counts["refused"] > 40, counts
    pulses = emu.valves.commands("PULSE")
    assert len(pulses) == counts["sent"]
    assert all(len(c.values_ms) == 3 and all(-800 <= v <= 600 for v in c.values_ms) for c in pulses)
    assert all(c.error is None for c in emu.valves.received) and emu.valves.received[-1].verb == "VENT"


def test_clip_warns_in_ms(paul_rig):
    emu, rig = paul_rig(valves={"max_inflate_ms": 600})
    valves = PaulValves(load_paul_rig(rig))
    try:
        with pytest.warns(ClampWarning, match=r"\(ms\): valve2 900->600"):
            assert valves.pulse([0, 900, -1000.4]) == (0, 600, -1000)
    finally:
        valves.close()


def _vent_after(emu, n: int) -> bool:
    return any(c.verb == "VENT" for c in emu.valves.commands()[n:])


@pytest.mark.parametrize("fault,error,words", [
    ({"lost": True}, SensorMissing, r"LOST in 3 consecutive readings.*bladders vented"),
    ({"freeze": True}, SensorMissing, r"frame number stuck"),
    ({"paused": True}, DeviceTimeout, r"no reply from camera tracker .* to TIP"),
    ({"garble_replies": 100}, DeviceProtocolError, r"no valid reply from camera tracker"),
])
def test_camera_faults_raise_and_vent(paul_rig, fault, error, words):
    emu, rig = paul_rig(camera={"stale_after_s": 0.1, "frame_period_s": 0.06})
    with PaulHardwareBackend.from_rig(rig) as hw:
        hw.command([200, 0, 0])
        n = len(emu.valves.commands())
        emu.camera.inject(**fault)
        with pytest.raises(error, match=words):
            for _ in range(10):  # a frozen counter needs stale_after_s to pass
                hw.solve_static()
                time.sleep(0.03)
        assert _vent_after(emu, n)
        emu.camera.inject(lost=False, freeze=False, paused=False, garble_replies=0)
        hw.solve_static()
        assert np.all(np.isfinite(hw.tip_poses()[0]))


def test_transient_camera_and_valve_faults_are_retried(paul_rig):
    emu, rig = paul_rig(valves={"timeout_s": 0.1, "retries": 2})
    with PaulHardwareBackend.from_rig(rig) as hw:
        emu.camera.inject(drop_replies=1, garble_replies=1)
        emu.valves.inject(garble_replies=1, bad_crc_replies=1)
        hw.command([100, 0, 0])
        hw.solve_static()
        assert emu.valves.applied_ms == (100, 0, 0) and np.all(np.isfinite(hw.read_sensors()))


def test_valve_timeout_disconnect_and_estop(paul_rig):
    emu, rig = paul_rig(valves={"timeout_s": 0.1, "retries": 1})
    with PaulHardwareBackend.from_rig(rig) as hw:
        hw.valves.estop()
        with pytest.raises(EStopLatched, match="resume"):
            hw.command([100, 0, 0])
        hw.valves.resume()
        hw.command([100, 0, 0])
        emu.valves.inject(drop_replies=100)
        with pytest.raises(DeviceTimeout, match=r"no reply .* to PULSE.*VENT FAILED"):
            hw.command([200, 0, 0])
        emu.valves.inject(drop_replies=0)
        emu.valves.disconnect()
        with pytest.raises(DeviceDisconnected):
            hw.command([10, 0, 0])
        with pytest.raises(DeviceDisconnected):
            hw.close()


def test_firmware_with_shorter_valve_times_is_refused(paul_rig):
    emu, rig = paul_rig()
    emu.valves.t_max_ms = 500
    with pytest.raises(DeviceMismatch, match="at most 500 ms, the rig file allows 1000 ms"):
        PaulValves(load_paul_rig(rig))
    assert not emu.valves.commands("PULSE")


def test_emulate_cli_serves_a_paul_rig(tmp_path):
    src = tmp_path / "paul.yaml"
    src.write_text(yaml.safe_dump(_doc(valves={"max_exhaust_ms": 300, "max_inflate_ms": 300},
                                       emulate={"firmware_max_ms": 300})))
    rig, received = tmp_path / "paul-emu.yaml", tmp_path / "rx.jsonl"
    proc = subprocess.Popen([sys.executable, "-m", "softenvs.hw.cli", "emulate", str(src), "--write-rig", str(rig),
                             "--log-received", str(received), "--duration", "30"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert wait_until(rig.exists, timeout_s=20.0), proc.stderr.read() if proc.poll() is not None else "no rig"
        with PaulHardwareBackend.from_rig(rig) as hw:
            hw.command([300, 0, 0])
            hw.settle(0.35)
            tip = hw.tip_poses()[0][0]
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "emulating rig paul2024: valves on" in out and "the camera" in out
    assert tip[0] < -3e-3 and 0.08 < tip[2] < 0.11  # bladder 1 (at +x) bends the hanging tip towards -x
    recs = [json.loads(line) for line in received.read_text().splitlines()]
    assert [r["values_ms"] for r in recs if r["verb"] == "PULSE"] == [[300, 0, 0]]
    assert recs[-1]["verb"] == "VENT" and all(r["device"] == "valves" for r in recs)


def test_protocol_md_pv1_ct1_example_is_exact():
    import re

    from softenvs.hw.paul import decode_ct1, decode_pv1

    text = (ROOT / "hw_bridge" / "PROTOCOL.md").read_text(encoding="utf-8")
    block = text.split("# Valve protocol PV1 and camera protocol CT1", 1)[1]
    valves = [decode_pv1(x.encode() + b"\n") for x in re.findall(r"^(?:to|from) valves:\s+(.*)$", block, flags=re.M)]
    camera = [decode_ct1(x.encode() + b"\n") for x in re.findall(r"^(?:to|from) camera:\s+(.*)$", block, flags=re.M)]
    assert [m.verb for m in valves] == ["PULSE", "ACK", "READ", "ACK"] and valves[0].ints() == (400, 0, -150)
    assert [m.verb for m in camera] == ["TIP", "ACK", "TIP", "ACK"] and camera[3].fields == ("413", "LOST")
