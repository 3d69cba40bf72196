"""``softenvs-hw``: the emulate command, the seed protocols, bad input and Ctrl-C."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from softenvs.hw import cli
from softenvs.hw.backend import HardwareBackend
from softenvs.hw.experiment import random_commands, sweep_commands
from softenvs.logs import load_log

from .hw_helpers import rig_doc, wait_until, write_yaml

ROOT = Path(__file__).resolve().parents[2]


def _run(argv, capsys):
    rc = cli.main([str(a) for a in argv])
    return rc, capsys.readouterr().err


def test_emulate_cli_writes_a_rig_file_and_logs_every_received_command(tmp_path):
    src = write_yaml(tmp_path / "rig.yaml", rig_doc())
    rig, received = tmp_path / "pty-rig.yaml", tmp_path / "received.jsonl"
    proc = subprocess.Popen([sys.executable, "-m", "softenvs.hw.cli", "emulate", str(src), "--write-rig", str(rig),
                             "--log-received", str(received), "--duration", "30"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert wait_until(rig.exists, timeout_s=20.0), proc.stderr.read() if proc.poll() is not None else "no rig"
        with HardwareBackend.from_rig(rig) as hw:
            hw.reset()
            hw.command([0.7, 0.0, 0.2, 0.0, 0.0, 1.1])
            hw.advance(0.05)
            hw.solve_static()
            pos = hw.tip_poses()[0]
        proc.send_signal(signal.SIGINT)  # Ctrl-C
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert "emulating rig test2seg" in out and "stopped:" in out
    assert 0.05 < pos[1, 2] < 0.09  # a distal tip some 80 mm out, as the simulator has it
    records = [json.loads(line) for line in received.read_text().splitlines()]
    reg = [r for r in records if r["device"] == "regulator"]
    trk = [r for r in records if r["device"] == "tracker"]
    sets = [r for r in reg if r["verb"] == "SET"]
    assert sets and sets[0]["values_bar"] == [0.7, 0.0, 0.2, 0.0, 0.0, 1.1] and sets[0]["values_mbar"][5] == 1100
    assert reg[-1]["verb"] == "VENT"  # closing the backend vented
    assert {"INIT", "PHSR", "PINIT", "PENA", "TSTART", "TX", "TSTOP"} <= {r["command"] for r in trk}
    assert all(r["error"] is None for r in records)
    t = [r["t_s"] for r in records]
    assert all(b >= a for a, b in zip(t, t[1:])) and t[0] >= 0


def test_protocol_seed000_records_a_log_that_softenvs_compare_reads(emulated_rig, tmp_path, capsys):
    emu, rig = emulated_rig()
    out = tmp_path / "seed000.csv"
    rc, err = _run(["protocol", "seed000", "--rig", rig, "--out", out, "--commands", 6, "--seed", 3,
                    "--settle", 0.1, "--sample-period", 0.03], capsys)
    assert rc == 0, err
    assert "done: 25 samples" in err  # rest + 6 x (3 during the hold + the reading)
    log = load_log(out)
    np.testing.assert_allclose(log.u[1:], np.repeat(random_commands(2, 6, 1.6, 3), 4, axis=0))
    assert np.all(log.u[0] == 0) and log.meta["hold_s"] == 0.1
    assert log.t[-1] - log.t[0] >= 6 * 0.1  # every hold really waited
    assert emu.regulator.setpoints_mbar == (0,) * 6  # vented at the end
    from softenvs import cli as softenvs_cli

    report = tmp_path / "compare.json"
    assert softenvs_cli.main(["compare", str(out), "--json", str(report)]) == 0
    assert json.loads(report.read_text())["rmse_mm"] < 0.2  # the emulated robot is the nominal simulator


def test_protocol_seed004_sweeps_every_chamber_up_and_down(emulated_rig, tmp_path, capsys):
    emu, rig = emulated_rig(1, regulator={"max_bar": 0.4})
    out = tmp_path / "seed004.csv"
    rc, err = _run(["protocol", "sweep", "--rig", rig, "--out", out, "--commands", 3, "--cycles", 2,
                    "--settle", 0.02], capsys)
    assert rc == 0, err
    log = load_log(out)
    assert len(log) == 1 + 3 * 2 * 5 and log.roles == ["distal_tip"]
    ch1 = log.u[1:11, 0]
    np.testing.assert_allclose(ch1, [0.05, 0.225, 0.4, 0.225, 0.05] * 2)
    assert np.all(log.u[1:11, 1:] == 0.05)  # the others stay preloaded
    np.testing.assert_allclose(log.u[11:21, 1], ch1)


def test_sweep_commands_follow_seed004():
    U = sweep_commands(3, 0.4)  # regulator-resolution steps, 4 cycles
    up = np.r_[0.05 + 0.00195 * np.arange(180), 0.4]
    cycle = np.r_[up, up[-2::-1]]
    assert U.shape == (3 * 4 * len(cycle), 3)
    np.testing.assert_allclose(U[: len(cycle), 0], cycle)
    np.testing.assert_allclose(U[4 * len(cycle): 5 * len(cycle), 1], cycle)
    assert U.max() == 0.4 and U.min() == 0.05
    with pytest.raises(ValueError, match="preload"):
        sweep_commands(3, 0.4, preload=0.5)


@pytest.mark.parametrize("argv, words", [
    (["protocol", "seed009", "--rig", "{rig}", "--out", "{out}"], "unknown protocol"),
    (["protocol", "seed001", "--rig", "{rig}", "--out", "{out}"], "needs a PaulSegment-v0 rig file"),
    (["protocol", "seed000", "--rig", "{missing}", "--out", "{out}"], "cannot read rig file"),
    (["protocol", "seed000", "--rig", "{bad}", "--out", "{out}"], "tracker.tips"),
    (["protocol", "seed000", "--rig", "{rig}", "--out", "{existing}"], "exists already"),
    (["protocol", "seed000", "--rig", "{rig}", "--out", "{out}", "--commands", "0"], "positive int"),
    (["protocol", "seed000", "--rig", "{rig}", "--out", "{out}", "--preload", "0.1"], "seed004 only"),
    (["protocol", "seed004", "--rig", "{rig}", "--out", "{out}", "--preload", "2"], "preload"),
    (["protocol", "seed000", "--out", "{out}"], "--rig"),
    (["emulate", "{rig}", "--write-rig", "{rig}"], "overwrite the rig file"),
    (["emulate", "{rig}", "--duration", "-1"], "positive float"),
    (["frobnicate"], "invalid choice"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, words):
    rig = write_yaml(tmp_path / "rig.yaml", rig_doc())
    bad = write_yaml(tmp_path / "bad.yaml", rig_doc(tracker={"tips": {"elbow": "0A"}}))
    existing = tmp_path / "existing.csv"
    existing.write_text("t_s\n")
    names = {"rig": rig, "out": tmp_path / "out.csv", "missing": tmp_path / "nope.yaml", "bad": bad,
             "existing": existing}
    rc, err = _run([a.format(**names) for a in argv], capsys)
    assert rc == 2
    assert err.count("\n") == 1 and err.startswith("softenvs-hw: error:") and words in err
    assert "Traceback" not in err
    assert not (tmp_path / "out.csv").exists()


def _ignore_sigint():  # what a background job of a non-interactive shell inherits
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@pytest.mark.parametrize("inherited", ["default", "ignored"])
def test_ctrl_c_during_a_protocol_vents_and_exits_130(emulated_rig, tmp_path, inherited):
    """Ctrl-C vents whatever SIGINT disposition the CLI inherited."""
    emu, rig = emulated_rig()
    out = tmp_path / "interrupted.csv"
    proc = subprocess.Popen([sys.executable, "-m", "softenvs.hw.cli", "protocol", "seed000", "--rig", str(rig),
                             "--out", str(out), "--commands", "500", "--settle", "0.5"],
                            cwd=ROOT, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_ignore_sigint if inherited == "ignored" else None)
    try:
        assert wait_until(lambda: out.exists() and out.read_text().count("\n") >= 3, timeout_s=30.0)
        assert wait_until(lambda: emu.regulator.state == "RUN" and any(emu.regulator.setpoints_mbar), 5.0)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "interrupted; regulators vented" in err and "Traceback" not in err
    assert emu.regulator.state == "VENTED" and emu.regulator.setpoints_mbar == (0,) * 6
    assert emu.regulator.commands()[-1].verb == "VENT" and emu.regulator.watchdog_trips == 0
    log = load_log(out)
    assert log.meta["recorder"]["complete"] is True  # closed cleanly on the way out
