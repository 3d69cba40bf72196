"""``softenvs-hw protocol --out``: checked before the rig is touched; --force replaces a log."""

from __future__ import annotations

import shutil
from pathlib import Path

from softenvs.hw import cli
from softenvs.logs import load_log

from .hw_helpers import rig_doc, write_yaml

RIGS = Path(__file__).resolve().parents[2] / "hw_bridge" / "rigs"


def _run(argv, capsys):
    rc = cli.main([str(a) for a in argv])
    return rc, capsys.readouterr().err


def test_log_on_the_rig_file_or_in_a_missing_directory_is_refused(tmp_path, capsys):
    rig = write_yaml(tmp_path / "rig.json", rig_doc())  # a YAML rig under a sidecar's name
    before = rig.read_bytes()
    rc, err = _run(["protocol", "seed000", "--rig", rig, "--out", tmp_path / "rig.csv"], capsys)
    assert rc == 2 and err.count("\n") == 1 and "is the input" in err, err
    assert rig.read_bytes() == before and not (tmp_path / "rig.csv").exists()
    rc, err = _run(["protocol", "seed000", "--rig", rig, "--out", tmp_path / "no" / "log.csv"], capsys)
    assert rc == 2 and "does not exist" in err, err


def test_robot_protocol_refuses_an_existing_log_before_connecting(tmp_path, capsys):
    rig = tmp_path / "paul.yaml"
    shutil.copy(RIGS / "paul2024.yaml", rig)  # its ports do not exist: connecting would fail
    out = tmp_path / "paul.csv"
    out.write_text("old\n")
    rc, err = _run(["protocol", "seed001", "--rig", rig, "--out", tmp_path / "paul", "--commands", 2],
                   capsys)
    assert rc == 2 and err.count("\n") == 1 and "exists already" in err and "--force" in err, err
    assert out.read_text() == "old\n"


def test_force_replaces_an_existing_log(emulated_rig, tmp_path, capsys):
    _, rig = emulated_rig()
    out = tmp_path / "seed000.csv"
    out.write_text("old\n")
    (tmp_path / "seed000.json").write_text("{}")
    args = ["protocol", "seed000", "--rig", rig, "--out", out, "--commands", 2, "--settle", 0.02]
    rc, err = _run(args, capsys)
    assert rc == 2 and "exists already" in err, err
    assert out.read_text() == "old\n"
    rc, err = _run(args + ["--force"], capsys)
    assert rc == 0, err
    log = load_log(out)
    assert len(log) == 3 and log.meta["recorder"]["complete"]  # rest + 2 readings, a fresh log
