"""Recorder: canonical logs that survive SIGKILL and load with softenvs.logs.load_log."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from softenvs.hw.record import Recorder, RecordError, TableRecorder
from softenvs.logs import load_log

from .hw_helpers import wait_until

ROOT = Path(__file__).resolve().parents[2]
ROLES = ["proximal_tip", "distal_tip"]


def _rows(path: Path) -> int:
    try:
        return max(0, path.read_bytes().count(b"\n") - 1)
    except FileNotFoundError:
        return 0


def test_rows_load_as_a_canonical_log_with_the_sidecar(tmp_path):
    with Recorder(tmp_path / "a", 6, ROLES, {"env": "SoftPneumatic2Seg-v0", "source": "test"}) as rec:
        assert rec.path.suffix == ".csv" and json.loads(rec.sidecar.read_text())["recorder"]["complete"] is False
        rec.mark_reset()
        for k in range(5):
            rec.append(100.0 + 0.5 * k, np.full(6, 0.1 * k), {"proximal_tip": [k, 0, 50], "distal_tip": [2 * k, 1, 80]})
    log = load_log(tmp_path / "a.csv")
    np.testing.assert_allclose(log.t, 0.5 * np.arange(5))
    np.testing.assert_allclose(log.u[:, 0], 0.1 * np.arange(5))
    np.testing.assert_allclose(log.pos["distal_tip"][:, 0], 2 * np.arange(5))
    assert log.roles == ROLES and log.meta["env"] == "SoftPneumatic2Seg-v0"
    assert log.meta["recorder"]["complete"] and log.meta["recorder"]["rows"] == 5
    assert log.meta["recorder"]["resets_t_s"] == [0.0]


def test_recorder_never_overwrites_and_refuses_bad_samples(tmp_path):
    rec = Recorder(tmp_path / "b.csv", 3, ["distal_tip"])
    with pytest.raises(RecordError, match="exists already"):
        Recorder(tmp_path / "b.csv", 3, ["distal_tip"])
    with pytest.raises(RecordError, match="NaN or inf"):
        rec.append(1.0, [0, np.nan, 0], [[0, 0, 0]])
    with pytest.raises(RecordError, match="shapes"):
        rec.append(1.0, [0, 0], [[0, 0, 0]])
    assert rec.rows == 0
    rec.append(1.0, [0, 0, 0], [[0, 0, 0]])
    rec.append(1.0, [0, 0, 0], [[1, 0, 0]])  # same clock reading: times must still increase
    rec.close()
    with pytest.raises(RecordError, match="closed"):
        rec.append(2.0, [0, 0, 0], [[0, 0, 0]])
    assert load_log(tmp_path / "b.csv").t.tolist() == [0.0, 1e-6]


_WRITER = textwrap.dedent("""
    import sys, time
    import numpy as np
    from softenvs.hw.record import Recorder
    rec = Recorder(sys.argv[1], 6, ["proximal_tip", "distal_tip"], {"env": "SoftPneumatic2Seg-v0"})
    k = 0
    while True:
        rec.append(time.monotonic(), np.full(6, (k % 16) / 10), [[0.1 * k, 1.0, 50.0], [0.2 * k, 2.0, 80.0]])
        k += 1
""")


def test_sigkill_loses_at_most_the_row_in_flight(tmp_path):
    path = tmp_path / "killed.csv"
    proc = subprocess.Popen([sys.executable, "-c", _WRITER, str(path)], cwd=ROOT)
    try:
        assert wait_until(lambda: _rows(path) >= 150, timeout_s=20.0), "the writer never got going"
        written = _rows(path)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=5)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    assert path.read_bytes().endswith(b"\n")  # no half row
    log = load_log(path)
    assert len(log) >= written
    k = np.arange(len(log))
    np.testing.assert_allclose(log.pos["proximal_tip"][:, 0], 0.1 * k, atol=1e-6)  # no row lost in between
    np.testing.assert_allclose(log.u[:, 0], (k % 16) / 10, atol=1e-9)
    assert log.meta["recorder"]["complete"] is False  # the sidecar from open is there and says so


def test_sigkill_of_a_recording_protocol_leaves_a_loadable_log_and_the_firmware_vents(emulated_rig, tmp_path):
    emu, rig = emulated_rig(emulate={"watchdog_ms": 300})
    out = tmp_path / "protocol.csv"
    proc = subprocess.Popen([sys.executable, "-m", "softenvs.hw.cli", "protocol", "seed000", "--rig", str(rig),
                             "--out", str(out), "--commands", "500", "--settle", "0.03"],
                            cwd=ROOT, stderr=subprocess.DEVNULL)
    try:
        assert wait_until(lambda: _rows(out) >= 8, timeout_s=30.0), "the protocol never recorded"
        assert emu.regulator.state == "RUN"
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=5)
    finally:
        if proc.poll() is None:
            proc.kill()
    killed_at = time.monotonic()
    log = load_log(out)
    assert len(log) >= 8 and log.meta["protocol"].startswith("seed 000")
    assert np.all(log.u <= 1.6) and np.any(log.u > 0)
    # nobody vents on SIGKILL but the firmware: its watchdog must within its 0.3 s
    assert wait_until(lambda: emu.regulator.state == "WDOG", timeout_s=1.5)
    assert time.monotonic() - killed_at < 1.5 and emu.regulator.setpoints_mbar == (0,) * 6
    assert os.path.exists(out.with_suffix(".json"))


def test_table_recorder_writes_a_robot_log_its_reader_loads(tmp_path):
    """The robots' own formats (here PAUL's): fixed header, t_s relative and increasing, refuses bad rows."""
    from softenvs.robots.paul_segment.logfile import HEADER, load_paul_log

    with pytest.raises(RecordError, match="start with t_s"):
        TableRecorder(tmp_path / "x", ["u1", "t_s"])
    rec = TableRecorder(tmp_path / "p", HEADER, {"env": "PaulSegment-v0", "hold_s": 0.5})
    assert json.loads(rec.sidecar.read_text())["recorder"]["complete"] is False
    with pytest.raises(RecordError, match="exists already"):
        TableRecorder(tmp_path / "p.csv", HEADER)
    with pytest.raises(RecordError, match=r"NaN or inf .*tip_y_mm"):
        rec.append(5.0, [-1000, -1000, -1000, 0.0, np.nan, 100.0, 6.8, 6.8, 6.8])
    with pytest.raises(RecordError, match="needs 9 values"):
        rec.append(5.0, [0.0] * 8)
    rec.append(5.0, [-1000, -1000, -1000, 0.0, 0.0, 100.0, 6.8, 6.8, 6.8])
    rec.append(5.0, [50, 0, 100, 3.0, -1.0, 101.0, 6.9, 6.7, 6.8])  # same clock reading: still increases
    assert load_paul_log(tmp_path / "p.csv").t.tolist() == [0.0, 1e-6]  # loads while open (crash-safe)
    rec.close(stopped_early=False)
    log = load_paul_log(tmp_path / "p.csv")
    assert log.meta["recorder"]["complete"] and log.meta["recorder"]["rows"] == 2 and log.meta["hold_s"] == 0.5
    np.testing.assert_allclose(log.u[1], [50, 0, 100])
    with pytest.raises(RecordError, match="closed"):
        rec.append(6.0, [0.0] * 9)
