"""``softenvs-hw protocol seed001|seed002|seed003``: the seeds' protocols on the emulated PAUL, DTPM and
trunk rigs, recorded crash-safely in each robot's own log format and read back by its log reader."""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from softenvs.hw.cli import main
from softenvs.hw.dtpm import DtpmEmulatedRig
from softenvs.hw.paul import PaulEmulatedRig
from softenvs.hw.robot_protocols import dtpm_commands, paul_commands, trunk_plan
from softenvs.hw.trunk import TrunkEmulatedRig
from softenvs.robots.paul_segment.logfile import load_paul_log
from softenvs.robots.scissor_dtpm.logfile import load_scissor_log
from softenvs.robots.trunk_arm.logfile import load_trunk_log

from .hw_helpers import wait_until

ROOT = Path(__file__).resolve().parents[2]
RIGS = ROOT / "hw_bridge" / "rigs"


def _rig(tmp_path, kind, shipped: str, edit) -> Path:
    doc = yaml.safe_load((RIGS / shipped).read_text())
    edit(doc)
    src = tmp_path / f"{kind}.yaml"
    src.write_text(yaml.safe_dump(doc))
    return src


def _paul_doc(doc):
    doc["valves"].update({"timeout_s": 1.0, "max_inflate_ms": 100, "max_exhaust_ms": 100})  # 3 levels: fast
    doc["settle"]["rest_s"] = 0.0


def _dtpm_doc(doc):
    doc["controller"]["timeout_s"] = 1.0
    doc["settle"]["rest_s"] = 0.0
    doc["emulate"]["effects"] = None  # the operator puts the loads on (the test swaps the emulated payload)


def _trunk_doc(doc, watchdog_ms=1000):
    doc["manifold"].update({"timeout_s": 1.0, "watchdog_s": 1.0})
    doc["mocap"]["timeout_s"] = 0.3
    doc["settle"] = {"rest_s": 0.0, "hold_s": 0.05, "vent_timeout_s": 2.0}
    doc["emulate"].update({"tau_s": 0.005, "watchdog_ms": watchdog_ms})


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if "error:" in ln]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


# ------------------------------------------------------------------------------------------ seed 001

def test_seed001_draws_the_synth_protocol():
    from softenvs.robots.paul_segment.synth import synth

    log = synth(3, 7, hold_s=1.0, noise=False)
    np.testing.assert_array_equal(paul_commands(3, 7), log.u[1::2])  # same combinations, same seed
    t = paul_commands(27, 1, max_inflate_ms=100)  # all 3^3 combinations of {0, 50, 100} ms
    assert len({tuple(r) for r in t}) == 27 and set(np.unique(t)) == {0.0, 50.0, 100.0}
    with pytest.raises(ValueError, match="exceed the 27 distinct"):
        paul_commands(28, 1, max_inflate_ms=100)


def test_seed001_on_the_emulated_paul_rig_loads_with_the_paul_reader(tmp_path, capsys):
    from softenvs.robots.paul_segment.loop import PaulAdapter

    with PaulEmulatedRig(_rig(tmp_path, "paul", "paul2024.yaml", _paul_doc)) as emu:
        rig = emu.write_rig(tmp_path / "paul-emulated.yaml")
        rc = main(["protocol", "seed001", "--rig", str(rig), "--out", str(tmp_path / "paul"), "--commands", "4",
                   "--settle", "0.05", "--seed", "3"])
        pulses = [c.values_ms for c in emu.valves.commands("PULSE")]
    assert rc == 0, capsys.readouterr().err
    log = load_paul_log(tmp_path / "paul.csv")
    PaulAdapter().check_log(log)  # what `softenvs diagnose --env PaulSegment-v0` runs on it
    assert len(log) == 8 and log.meta["recorder"]["complete"] and log.meta["hold_s"] == 0.05
    np.testing.assert_array_equal(log.u[0::2], -100.0)  # full deflation before every point
    np.testing.assert_array_equal(log.u[1::2], paul_commands(4, 3, max_inflate_ms=100))
    assert [tuple(map(float, p)) for p in pulses] == [tuple(r) for r in log.u]  # the log holds what went out
    assert np.all(np.diff(log.t) >= 0.05)  # each row is held before the next command
    assert np.all(np.isfinite(log.pos["tip"])) and np.all((log.volts > 0) & (log.volts < 12))


def test_ctrl_c_during_seed001_vents_the_bladders_and_closes_the_log(tmp_path):
    with PaulEmulatedRig(_rig(tmp_path, "paul", "paul2024.yaml", _paul_doc)) as emu:
        rig = emu.write_rig(tmp_path / "paul-emulated.yaml")
        out = tmp_path / "interrupted.csv"
        proc = subprocess.Popen([sys.executable, "-m", "softenvs.hw.cli", "protocol", "seed001", "--rig", str(rig),
                                 "--out", str(out), "--commands", "20", "--settle", "0.3"],
                                cwd=ROOT, stderr=subprocess.PIPE, text=True)
        try:
            assert wait_until(lambda: _rows(out) >= 3, timeout_s=60.0), "the protocol never recorded"
            proc.send_signal(signal.SIGINT)
            _, err = proc.communicate(timeout=10)
        finally:
            if proc.poll() is None:
                proc.kill()
        last = emu.valves.commands()[-1].verb
    assert proc.returncode == 130, err
    assert "interrupted; bladders vented" in err and "Traceback" not in err
    assert last == "VENT"
    log = load_paul_log(out)
    assert 3 <= len(log) < 40 and log.meta["recorder"]["complete"] and log.meta["stopped_early"] is True


# ------------------------------------------------------------------------------------------ seed 002

def _payload_setter(emu):
    """The operator: each Enter puts the next load (kg) on the emulated platform, whose sensor then reports it."""
    from softenvs.envs.base import parse_effects
    from softenvs.robots.scissor_dtpm import spec as dspec
    from softenvs.robots.scissor_dtpm.sim import Measurement, ScissorSim

    class Operator:
        def __init__(self, masses_kg):
            self.masses, self.asked = list(masses_kg), 0

        def readline(self):
            self.asked += 1
            if not self.masses:
                return ""  # the operator left
            m = self.masses.pop(0)
            robot = dspec.RobotSpec()
            sim = ScissorSim(robot, parse_effects({"payload": {"mass_kg": m}} if m else None, robot),
                             Measurement(noise_m=0.0, load_noise_kg=0.0))
            sim.reset(np.random.default_rng(0))
            with emu.controller._lock:
                emu.controller.sim = sim
            return "\n"

    return Operator


def test_seed002_load_blocks_confirmed_by_the_gravity_sensor(tmp_path, capsys, monkeypatch):
    from softenvs.robots.scissor_dtpm.loop import DtpmAdapter
    from softenvs.robots.scissor_dtpm.synth import LOADS_KG, synth

    with DtpmEmulatedRig(_rig(tmp_path, "dtpm", "dtpm2024.yaml", _dtpm_doc)) as emu:
        rig = emu.write_rig(tmp_path / "dtpm-emulated.yaml")
        # the seed's six loads; before block 3 the operator first forgets to change the weight
        operator = _payload_setter(emu)([0.0, 0.05, 0.05, 0.10, 0.15, 0.20, 0.30])
        monkeypatch.setattr(sys, "stdin", operator)
        rc = main(["protocol", "seed002", "--rig", str(rig), "--out", str(tmp_path / "dtpm"), "--commands", "12",
                   "--settle", "0.02", "--seed", "5"])
    err = capsys.readouterr().err
    assert rc == 0, err
    assert operator.asked == 7 and re.search(r"sensor reads (49|50|51)\.\d g, not 100 g \(\+-5 g\)", err), err
    assert err.count("put ") == 6 and "load block 6/6: put 300 g on the platform" in err
    log = load_scissor_log(tmp_path / "dtpm.csv")
    DtpmAdapter().check_log(log)  # what `softenvs diagnose --env ScissorDTPM-v0` runs on it
    np.testing.assert_array_equal(log.u, dtpm_commands(12, 5))
    np.testing.assert_array_equal(log.u, synth(12, 5, sampling="manipulability").u)  # the seed's sampler
    blocks = np.repeat(1e3 * np.asarray(LOADS_KG), 2)  # np.array_split of 12 commands into 6 blocks
    np.testing.assert_allclose(log.channels["load_g"], blocks, atol=2.0)
    assert log.meta["loads_g"] == [0.0, 50.0, 100.0, 150.0, 200.0, 300.0]
    # the platform is where the measured encoder angles put it (seed's forward kinematics)
    from softenvs.robots.scissor_dtpm import kinematics as K
    for k in range(len(log)):
        xy = K.forward_kinematics(*np.deg2rad([log.channels["theta1_enc_deg"][k], log.channels["theta2_enc_deg"][k]]),
                                  point="center")
        np.testing.assert_allclose(log.pos["platform"][k, :2], np.asarray(xy) * 1e3, atol=1e-3)


def test_seed002_stops_cleanly_when_the_operator_does_not_confirm(tmp_path, capsys, monkeypatch):
    with DtpmEmulatedRig(_rig(tmp_path, "dtpm", "dtpm2024.yaml", _dtpm_doc)) as emu:
        rig = emu.write_rig(tmp_path / "dtpm-emulated.yaml")
        monkeypatch.setattr(sys, "stdin", _payload_setter(emu)([0.0]))  # confirms block 1, then EOF
        rc = main(["protocol", "seed002", "--rig", str(rig), "--out", str(tmp_path / "dtpm"), "--commands", "4",
                   "--settle", "0.02", "--loads", "0,100"])
    assert rc == 2
    assert "load block 2 (100 g) was not confirmed" in _one_line_error(capsys)
    log = load_scissor_log(tmp_path / "dtpm.csv")
    assert len(log) == 2 and log.meta["recorder"]["complete"] and log.meta["stopped_early"] is True


# ------------------------------------------------------------------------------------------ seed 003

def test_seed003_sweep_motif_loads_with_the_trunk_reader(tmp_path, capsys):
    from softenvs.robots.trunk_arm.loop import TrunkAdapter
    from softenvs.robots.trunk_arm.synth import motif_commands

    with TrunkEmulatedRig(_rig(tmp_path, "trunk", "truby2020.yaml", _trunk_doc)) as emu:
        rig = emu.write_rig(tmp_path / "trunk-emulated.yaml")
        rc = main(["protocol", "seed003", "--rig", str(rig), "--out", str(tmp_path / "trunk"), "--motif", "sweep",
                   "--commands", "6", "--settle", "0.1", "--sample-period", "0.05"])
    assert rc == 0, capsys.readouterr().err
    log = load_trunk_log(tmp_path / "trunk.csv")
    TrunkAdapter().check_log(log)  # what `softenvs diagnose --env TrunkArm-v0` runs on it
    sweep = np.array([u for u, _ in motif_commands("sweep", np.random.default_rng(0))[:6]])
    assert len(log) == 12  # two samples per 0.1 s hold
    np.testing.assert_allclose(log.u, np.repeat(sweep, 2, axis=0))  # S3 actuator 1: 0, 10, ..., 50 kPa
    x3 = log.pos["seg3_tip"][1::2, 0]  # late sample of each hold
    assert np.all(np.diff(x3) < 0) and x3[0] - x3[-1] > 5.0  # inflating S3 actuator 1 bends the tip away
    v9 = log.voltage[1::2, 8]  # strip 9 runs along S3 actuator 1: its voltage follows the pressure
    assert np.all(np.diff(v9) < 0) or np.all(np.diff(v9) > 0)
    for r in log.roles:
        np.testing.assert_allclose(np.linalg.norm(log.quat[r], axis=1), 1.0, atol=1e-5)


def test_seed003_plan_is_the_synth_motif_draw():
    from softenvs.robots.trunk_arm.synth import MOTIFS, motif_commands

    plan = trunk_plan("mixed", 150, seed=4)
    rng = np.random.default_rng(4)
    ref = []
    while len(ref) < 150:
        ref += motif_commands(MOTIFS[int(rng.integers(len(MOTIFS)))], rng)
    assert len(plan) == 150
    for (u, h), (v, g) in zip(plan, ref):
        np.testing.assert_array_equal(u, v)
        assert h == g
    one_pass = trunk_plan("mixed", None, seed=4)
    assert len(one_pass) == sum(len(motif_commands(m, np.random.default_rng(0))) for m in MOTIFS)
    assert all(h == 0.2 for _, h in trunk_plan("step", None, 0, hold_s=0.2))


def _rows(path: Path) -> int:
    try:
        return max(0, path.read_bytes().count(b"\n") - 1)
    except FileNotFoundError:
        return 0


def test_sigkill_of_a_trunk_protocol_leaves_a_loadable_log_and_the_firmware_vents(tmp_path):
    with TrunkEmulatedRig(_rig(tmp_path, "trunk", "truby2020.yaml", lambda d: _trunk_doc(d, 300))) as emu:
        rig = emu.write_rig(tmp_path / "trunk-emulated.yaml")
        out = tmp_path / "killed.csv"
        proc = subprocess.Popen([sys.executable, "-m", "softenvs.hw.cli", "protocol", "seed003", "--rig", str(rig),
                                 "--out", str(out), "--motif", "random", "--settle", "0.1", "--sample-period",
                                 "0.05"], cwd=ROOT, stderr=subprocess.DEVNULL)
        try:
            assert wait_until(lambda: _rows(out) >= 10, timeout_s=60.0), "the protocol never recorded"
            assert wait_until(lambda: emu.regulator.state == "RUN", timeout_s=5.0)
            written = _rows(out)
            proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=5)
        finally:
            if proc.poll() is None:
                proc.kill()
        assert proc.returncode == -signal.SIGKILL
        # nobody vents on SIGKILL but the manifold firmware: its 0.3 s watchdog must
        assert wait_until(lambda: emu.regulator.state == "WDOG", timeout_s=1.5)
        assert emu.regulator.setpoints_mbar == (0,) * 16
    assert out.read_bytes().endswith(b"\n")  # no half row
    log = load_trunk_log(out)
    assert len(log) >= written and np.any(log.u > 0)
    assert np.all((log.u == 0) | ((log.u >= 50) & (log.u <= 120)))  # the random motif: off or 50..120 kPa
    assert json.loads(out.with_suffix(".json").read_text())["recorder"]["complete"] is False


# ------------------------------------------------------------------------------------------ bad input

@pytest.mark.parametrize("argv, words", [
    (["seed001", "--rig", "{paul}", "--motif", "sweep"], "--motif applies to seed003 only"),
    (["seed003", "--rig", "{trunk}", "--loads", "0,50"], "--loads applies to seed002 only"),
    (["seed001", "--rig", "{paul}", "--sample-period", "0.1"], "--sample-period applies to"),
    (["seed000", "--rig", "{paul}", "--cycles", "2"], "--cycles applies to seed004 only"),
    (["seed002", "--rig", "{paul}"], "needs a ScissorDTPM-v0 rig file"),
    (["seed003", "--rig", "{dtpm}"], "needs a TrunkArm-v0 rig file"),
    (["seed000", "--rig", "{trunk}"], "regulator + Aurora rig"),
    (["seed002", "--rig", "{dtpm}", "--loads", "0,400"], "0..350 g"),
    (["seed002", "--rig", "{dtpm}", "--loads", "zero"], "loads in g"),
    (["seed002", "--rig", "{dtpm}", "--commands", "3"], "6 loads need at least as many commands"),
    (["seed002", "--rig", "{dtpm}", "--sampling", "grid"], "invalid choice"),
    (["seed001", "--rig", "{paul}", "--commands", "10000"], "distinct 50 ms combinations"),
    (["seed003", "--rig", "{trunk}", "--motif", "wave"], "invalid choice"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, words):
    names = {"paul": RIGS / "paul2024.yaml", "dtpm": RIGS / "dtpm2024.yaml", "trunk": RIGS / "truby2020.yaml"}
    out = tmp_path / "out.csv"
    rc = main(["protocol"] + [a.format(**names) for a in argv] + ["--out", str(out)])
    assert rc == 2
    assert words in _one_line_error(capsys)
    assert not out.exists()
