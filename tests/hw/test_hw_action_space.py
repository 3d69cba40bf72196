"""The hardware env's action space is the rig file's command limits, per channel, for every rig kind
(pressure regulators of seed 000 and of the FiberSPA module, the trunk manifold in kPa, DTPM pulse
widths in us, PAUL signed valve times in ms); commands at those limits pass without a clamp, and a
command inside the simulator's range but beyond the rig's is refused by the env itself."""

from __future__ import annotations

import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

import softenvs  # noqa: F401  (registers the envs)
from softenvs.hw.dtpm import DtpmEmulatedRig
from softenvs.hw.paul import PaulEmulatedRig
from softenvs.hw.trunk import TrunkEmulatedRig

ROOT = Path(__file__).resolve().parents[2]
RIGS = ROOT / "hw_bridge" / "rigs"


def _shipped(name: str, **overrides) -> dict:
    doc = yaml.safe_load((RIGS / name).read_text())
    for key, value in overrides.items():
        doc[key] = {**doc.get(key, {}), **value} if isinstance(value, dict) else value
    return doc


@pytest.fixture
def start(tmp_path):
    """start(EmulatorClass, doc) -> path of the emulated rig file; emulators stopped afterwards."""
    started = []

    def run(cls, doc):
        src = tmp_path / f"rig{len(started)}.yaml"
        src.write_text(yaml.safe_dump(doc))
        emu = cls(src).start()
        started.append(emu)
        return emu.write_rig(tmp_path / f"rig{len(started) - 1}-emulated.yaml")

    yield run
    for emu in started:
        emu.stop()


def _check(env, lo, hi, beyond):
    """Bounds equal the limits (float32, rounded outward); the limits step clean; ``beyond`` raises."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    space = env.action_space
    assert space.dtype == np.float32 and space.shape == lo.shape
    np.testing.assert_allclose(space.low, lo, rtol=0, atol=1e-6)
    np.testing.assert_allclose(space.high, hi, rtol=0, atol=1e-6)
    assert np.all(space.low.astype(float) <= lo) and np.all(space.high.astype(float) >= hi)
    env.reset(seed=0)
    for a in (hi, space.high):  # the rig's own numbers and the Box's float32 edge
        with warnings.catch_warnings():
            warnings.simplefilter("error", UserWarning)  # ClampWarning is a UserWarning
            env.step(a)
        sent = np.asarray(env.unwrapped.sim.commanded, float)
        assert np.all(sent <= hi + 1e-9) and np.all(sent >= lo - 1e-9), sent
    with pytest.raises(ValueError) as err:
        env.step(beyond)
    assert "\n" not in str(err.value) and "outside" in str(err.value)


def test_pneumatic_two_segment_rig_per_channel_limits(emulated_rig):
    lo, hi = [0.0, 0.1, 0.0, 0.0, 0.0, 0.05], [1.6, 1.5, 1.4, 1.6, 1.2, 1.0]
    _, rig = emulated_rig(2, regulator={"min_bar": lo, "max_bar": hi})
    env = gym.make("SoftPneumatic2Seg-v0", backend="hardware", rig=str(rig), settle_time=0.05,
                   invalid_action="raise")
    try:
        sim_env = gym.make("SoftPneumatic2Seg-v0")
        assert float(sim_env.action_space.high.max()) == pytest.approx(1.8)  # the simulator's range
        sim_env.close()
        beyond = np.array(hi) - 0.1
        beyond[4] = 1.7  # inside the simulator's 0-1.8 bar, above this channel's 1.2 bar
        _check(env, lo, hi, beyond)
    finally:
        env.close()


def test_fiberspa_regulator_rig_bounds_the_one_segment_env(emulated_rig):
    """hw_bridge/rigs/fiberspa.yaml: three regulators, 0-0.4 bar, one tip sensor."""
    fiber = yaml.safe_load((RIGS / "fiberspa.yaml").read_text())["regulator"]
    lo, hi = [fiber["min_bar"]] * 3, [fiber["max_bar"]] * 3
    _, rig = emulated_rig(1, regulator={"min_bar": fiber["min_bar"], "max_bar": fiber["max_bar"]})
    env = gym.make("SoftPneumatic1Seg-v0", backend="hardware", rig=str(rig), settle_time=0.05,
                   invalid_action="raise")
    try:
        _check(env, lo, hi, np.array([0.2, 0.5, 0.2]))
    finally:
        env.close()


def test_trunk_rig_per_chamber_kpa_limits(start):
    hi = [120.0, 110.0, 100.0, 90.0] * 3
    rig = start(TrunkEmulatedRig, _shipped(
        "truby2020.yaml",
        manifold={"max_kpa": hi, "min_kpa": 5.0, "timeout_s": 1.0},
        mocap={"timeout_s": 0.3, "missing_retries": 2},
        settle={"rest_s": 0.0, "hold_s": 0.05, "vent_timeout_s": 2.0, "vent_tolerance_kpa": 6.0},
        emulate={"tau_s": 0.005}))
    env = gym.make("TrunkArm-v0", backend="hardware", rig=str(rig), settle_time=0.2,
                   invalid_action="raise")
    try:
        beyond = np.full(12, 50.0)
        beyond[3] = 95.0  # inside the simulator's range, above chamber 4's 90 kPa
        _check(env, [5.0] * 12, hi, beyond)
    finally:
        env.close()


def test_dtpm_rig_per_servo_pulse_width_limits(start):
    lo, hi = [1150, 1200], [1650, 1600]
    rig = start(DtpmEmulatedRig, _shipped(
        "dtpm2024.yaml", controller={"min_us": lo, "max_us": hi, "timeout_s": 1.0},
        settle={"rest_s": 0.0}))
    env = gym.make("ScissorDTPM-v0", backend="hardware", rig=str(rig), settle_time=0.05,
                   invalid_action="raise")
    try:
        _check(env, lo, hi, np.array([1400.0, 1120.0]))  # simulator: 1100-1700 us
    finally:
        env.close()


def test_paul_rig_signed_valve_time_limits(start):
    rig = start(PaulEmulatedRig, _shipped(
        "paul2024.yaml", valves={"max_inflate_ms": 300, "max_exhaust_ms": 200, "timeout_s": 1.0},
        camera={"timeout_s": 0.2, "missing_retries": 2}, settle={"rest_s": 0.0}))
    env = gym.make("PaulSegment-v0", backend="hardware", rig=str(rig), settle_time=1.0,
                   invalid_action="raise")
    try:
        _check(env, [-200.0] * 3, [300.0] * 3, np.array([100.0, 500.0, 0.0]))  # sim: +-1000 ms
    finally:
        env.close()
