"""Seed 002's DTPM: the DT1 servo controller driver and backend against the pty emulator (ScissorSim inside)."""

from __future__ import annotations

import json
import math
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

from softenvs.hw import dtpm
from softenvs.hw.dtpm import DtpmController, DtpmEmulatedRig, DtpmHardwareBackend, load_dtpm_rig, make_dtpm_env
from softenvs.hw.errors import (DeviceDisconnected, DeviceMismatch, DeviceProtocolError, DeviceTimeout, EStopLatched,
                              RigError)
from softenvs.hw.safety import ClampWarning, CommandError

from .hw_helpers import wait_until

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "hw_bridge" / "rigs" / "dtpm2024.yaml"


def _doc(**overrides) -> dict:
    doc = yaml.safe_load(SHIPPED.read_text())
    doc["controller"].update({"timeout_s": 1.0})
    doc["settle"]["rest_s"] = 0.0
    doc["encoders"]["zero_counts"] = [100, 4000]  # a calibration that wraps: the bridge must undo it
    doc["encoders"]["sign"] = [1, -1]
    for key, value in overrides.items():
        doc[key] = {**doc.get(key, {}), **value} if isinstance(value, dict) else value
    return doc


@pytest.fixture
def dtpm_rig(tmp_path):
    started = []

    def make(**overrides):
        src = tmp_path / f"dtpm{len(started)}.yaml"
        src.write_text(yaml.safe_dump(_doc(**overrides)))
        emu = DtpmEmulatedRig(src).start()
        started.append(emu)
        return emu, emu.write_rig(tmp_path / f"dtpm{len(started) - 1}-emulated.yaml")

    yield make
    for emu in started:
        emu.stop()


def test_codec_and_encoder_calibration():
    line = dtpm.encode("PWM", 7, [1100, 1700])
    assert line.startswith(b"PWM 7 1100 1700 *") and dtpm.decode(line).ints() == (1100, 1700)
    with pytest.raises(dtpm.ChecksumError):
        dtpm.decode(line.replace(b"1700", b"1701"))
    rig = load_dtpm_rig(SHIPPED)
    assert rig.min_us == (1100, 1100) and rig.max_us == (1700, 1700) and rig.counts_per_rev == 4096
    r2 = dtpm.dtpm_rig_from_mapping(_doc())
    a = np.array([0.0873, 1.1345])
    assert np.allclose(r2.angles(r2.counts(a)), a, atol=2 * math.pi / 4096)


def test_bad_rig_files_fail_in_one_line(tmp_path):
    for bad, key in [({"controller": {"max_us": 1800}}, "controller.max_us"),
                     ({"controller": {"min_us": 1600, "max_us": 1500}}, "controller"),
                     ({"encoders": {"sign": [1, 0]}}, "encoders.sign"),
                     ({"settle": {"home_us": 1090}}, "settle.home_us"),
                     ({"emulate": {"firmware_max_us": 1600}}, "emulate"),
                     ({"controller": {"speed": 3}}, "controller")]:
        p = tmp_path / "bad.yaml"
        p.write_text(yaml.safe_dump(_doc(**bad)))
        with pytest.raises(RigError) as err:
            load_dtpm_rig(p)
        assert "\n" not in str(err.value) and str(p) in str(err.value) and key in str(err.value), str(err.value)


def test_env_on_the_emulated_rig_matches_the_simulator(dtpm_rig):
    from softenvs.robots.scissor_dtpm import kinematics as K

    emu, rig = dtpm_rig()
    env = make_dtpm_env(rig, settle_time=0.05)
    try:
        obs0, _ = env.reset(seed=0)
        obs, reward, term, trunc, info = env.step(np.array([1200.0, 1650.0], np.float32))
    finally:
        env.unwrapped.sim.close()
    sim = emu.controller.sim  # the emulator's simulator, at the applied command
    assert np.allclose(obs[2:4], sim.encoder_angles(), atol=2 * math.pi / 4096)
    assert np.allclose(obs[:2], K.forward_kinematics(*obs[2:4], point="center"))
    assert np.allclose(obs[:2], sim.platform_position(), atol=2e-3)
    assert not np.allclose(obs[:2], obs0[:2], atol=0.01)  # the step moved the platform
    assert abs(obs[4] - 0.15) < 0.003  # payload 150 g, 0.5 g noise, 0.1 g resolution
    pwms = emu.controller.commands("PWM")
    assert [c.values_us for c in pwms] == [(1400, 1400), (1200, 1650)]
    assert np.allclose(info["commanded_pwm"], [1200, 1650])


inputs = st.one_of(
    st.lists(st.one_of(st.floats(-1e4, 1e4), st.integers(-5000, 5000), st.floats(allow_nan=True, allow_infinity=True)),
             min_size=2, max_size=2),
    st.lists(st.floats(900, 2000), min_size=2, max_size=2),
    st.lists(st.floats(-1e308, 1e308), min_size=0, max_size=4),
    hnp.arrays(st.sampled_from([np.float64, np.float32, np.int16, np.uint16, np.complex64, np.bool_]),
               st.sampled_from([(2,), (2,), (1,), (3,), (2, 1), ()])),
    st.one_of(st.none(), st.text(max_size=3), st.integers(), st.floats(), st.dictionaries(st.integers(), st.floats())),
    st.lists(st.one_of(st.none(), st.text(max_size=2), st.complex_numbers(), st.integers(-(10**400), 10**400)),
             min_size=2, max_size=2),
)


def test_property_no_out_of_limit_pwm_reaches_the_controller(dtpm_rig):
    """Random inputs through the real driver; the rig allows [1150, 1650] us, the firmware [1000, 2000] us,
    so the bridge alone keeps every PWM the emulator received inside the rig's limits."""
    emu, rig = dtpm_rig(controller={"min_us": 1150, "max_us": 1650})
    ctl = DtpmController(load_dtpm_rig(rig))
    counts = {"sent": 0, "refused": 0}
    try:
        @settings(max_examples=300, deadline=None, suppress_health_check=list(HealthCheck))
        @given(u=inputs)
        def run(u):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ClampWarning)
                try:
                    sent = ctl.set_pwm(u)
                except CommandError as exc:
                    assert "\n" not in str(exc) and " bar" not in str(exc)
                    counts["refused"] += 1
                    return
            counts["sent"] += 1
            assert all(1150 <= s <= 1650 for s in sent)

        run()
    finally:
        ctl.close()
    assert counts["sent"] > 40 and counts["refused"] > 40, counts
    pwms = emu.controller.commands("PWM")
    assert len(pwms) == counts["sent"]
    assert all(len(c.values_us) == 2 and all(1150 <= v <= 1650 for v in c.values_us) for c in pwms)
    assert all(c.error is None for c in emu.controller.received)


def test_clip_warns_in_us(dtpm_rig):
    emu, rig = dtpm_rig()
    with DtpmController(load_dtpm_rig(rig)) as ctl:
        with pytest.warns(ClampWarning, match=r"\(us\): servo1 2500->1700"):
            assert ctl.set_pwm([2500, 1300.4]) == (1700, 1300)
    assert emu.controller.applied_us == (1700, 1300)


@pytest.mark.parametrize("fault", ["garble_replies", "bad_crc_replies", "partial_replies", "drop_replies", "nak_crc"])
def test_transient_faults_are_retried(dtpm_rig, fault):
    emu, rig = dtpm_rig(controller={"timeout_s": 0.1, "retries": 2})
    with DtpmController(load_dtpm_rig(rig)) as ctl:
        emu.controller.inject(**{fault: 2})
        assert ctl.set_pwm([1300, 1500]) == (1300, 1500)
        assert ctl.read().state == "RUN"


def test_persistent_faults_and_disconnect_raise_clear_errors(dtpm_rig):
    emu, rig = dtpm_rig(controller={"timeout_s": 0.1, "retries": 1})
    with DtpmHardwareBackend.from_rig(rig) as hw:
        hw.command([1300, 1500])
        emu.controller.inject(drop_replies=100)
        with pytest.raises(DeviceTimeout, match=r"no reply .* to PWM .*servos hold \[1300, 1500\] us"):
            hw.command([1200, 1200])
        emu.controller.inject(drop_replies=0, garble_replies=100)
        with pytest.raises(DeviceProtocolError, match="no valid reply .* to READ"):
            hw.solve_static()
        emu.controller.inject(garble_replies=0)
        emu.controller.disconnect()
        with pytest.raises(DeviceDisconnected):
            hw.solve_static()


def test_estop_latches_until_resume(dtpm_rig):
    emu, rig = dtpm_rig()
    with DtpmController(load_dtpm_rig(rig)) as ctl:
        ctl.set_pwm([1300, 1300])
        ctl.estop()
        with pytest.raises(EStopLatched, match="resume"):
            ctl.set_pwm([1400, 1400])
        assert ctl.read().state == "ESTOP" and emu.controller.applied_us == (1300, 1300)
        ctl.resume()
        assert ctl.set_pwm([1400, 1400]) == (1400, 1400)


def test_firmware_narrower_than_the_rig_or_other_encoders_is_refused(dtpm_rig, tmp_path):
    emu, rig = dtpm_rig()
    emu.controller.min_us = (1200, 1100)  # firmware compiled with a narrower range than the rig file
    with pytest.raises(DeviceMismatch, match=r"servo 1: rig limits 1100..1700 us exceed the firmware's 1200..1700 us"):
        DtpmController(load_dtpm_rig(rig))
    emu.controller.min_us = (1000, 1000)
    doc = yaml.safe_load(Path(rig).read_text())
    doc["encoders"].update(counts_per_rev=1024, zero_counts=[0, 0])
    other = tmp_path / "enc.yaml"
    other.write_text(yaml.safe_dump(doc))
    with pytest.raises(DeviceMismatch, match="4096 counts per turn"):
        DtpmController(load_dtpm_rig(other))
    assert not emu.controller.commands("PWM")  # refused before any command


def test_emulate_cli_serves_a_dtpm_rig(tmp_path):
    src = tmp_path / "dtpm.yaml"
    src.write_text(yaml.safe_dump(_doc()))
    rig, received = tmp_path / "dtpm-emu.yaml", tmp_path / "rx.jsonl"
    proc = subprocess.Popen([sys.executable, "-m", "softenvs.hw.cli", "emulate", str(src), "--write-rig", str(rig),
                             "--log-received", str(received), "--duration", "30"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert wait_until(rig.exists, timeout_s=20.0), proc.stderr.read() if proc.poll() is not None else "no rig"
        with DtpmHardwareBackend.from_rig(rig) as hw:
            hw.command([1100, 1100])
            hw.solve_static()
            pos = hw.platform_position()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "emulating rig dtpm2024: servo controller on" in out and "stopped: the servo controller" in out
    assert pos[1] > 1.3  # fully deployed (65 deg): the platform some 1.45 m up
    recs = [json.loads(line) for line in received.read_text().splitlines()]
    assert [r["values_us"] for r in recs if r["verb"] == "PWM"] == [[1100, 1100]]
    assert {r["verb"] for r in recs} == {"PING", "READ", "PWM"} and all(r["device"] == "dtpm" for r in recs)
    t = [r["t_s"] for r in recs]
    assert 0 <= t[0] < 30 and all(b >= a for a, b in zip(t, t[1:]))


def test_protocol_md_dt1_example_is_exact():
    import re

    text = (ROOT / "hw_bridge" / "PROTOCOL.md").read_text(encoding="utf-8")
    block = text.split("# Servo controller protocol DT1", 1)[1].split("\n# ", 1)[0]
    lines = re.findall(r"^(?:to|from) controller:\s+(.*)$", block, flags=re.M)
    msgs = [dtpm.decode(line.encode() + b"\n") for line in lines]
    assert [m.verb for m in msgs] == ["PING", "ACK", "PWM", "ACK", "READ", "ACK"]
    assert msgs[2].ints() == (1200, 1650) and msgs[5].fields[0] == "RUN"
