"""No output ever replaces an input or an existing file unasked (softenvs.outputs and the CLI)."""

from __future__ import annotations

import json
import os
import shutil

import numpy as np
import pytest

from softenvs import outputs
from softenvs.cli import main
from softenvs.logs import load_log
from softenvs.outputs import OutputError, atomic_paths, log_outputs, plan_outputs


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """A 3-command synthetic log and a nominal model file, made once."""
    from softenvs.modelfile import save_model
    from softenvs.robots.pneumatic import spec as pspec
    from softenvs.sim.simulator import Measurement

    d = tmp_path_factory.mktemp("tiny")
    assert main(["synth", "--commands", "3", "--seed", "1", "--out", str(d / "log.csv")]) == 0
    save_model(d / "model.yaml", "SoftPneumatic2Seg-v0", pspec.RobotSpec(), Measurement(), [])
    return d


@pytest.fixture
def work(tiny, tmp_path):
    """tmp_path holding log.csv + log.json, model.yaml, a hard link to the log, an existing file."""
    for f in ("log.csv", "log.json", "model.yaml"):
        shutil.copy(tiny / f, tmp_path / f)
    os.link(tmp_path / "log.csv", tmp_path / "link.csv")
    (tmp_path / "exist.json").write_text('{"keep": true}')
    (tmp_path / "exist.csv").write_text("keep me\n")
    return tmp_path


@pytest.fixture
def no_work(monkeypatch):
    """Make every simulation / fit entry point fail if called: a refusal must come first."""
    import softenvs.diagnose
    import softenvs.fit
    import softenvs.loop.generic
    import softenvs.replay

    def boom(*a, **k):
        raise AssertionError("work started before the outputs were checked")

    for mod, names in ((softenvs.replay, ("synth", "replay", "replay_log")),
                       (softenvs.fit, ("fit_model",)),
                       (softenvs.diagnose, ("diagnose", "auto_calibrate")),
                       (softenvs.loop.generic, ("calibrate", "diagnose"))):
        for n in names:
            monkeypatch.setattr(mod, n, boom)


def _snapshot(d):
    return {p.name: p.read_bytes() for p in sorted(d.iterdir()) if p.is_file()}


REFUSED = [
    # (argv, words in the one-line error)
    (["synth", "--commands", "3", "--model", "{model}", "--out", "{model}"], "is the input"),
    (["synth", "--commands", "3", "--out", "{exist_csv}"], "exists already"),
    (["synth", "--commands", "3", "--out", "{d}/new.json"], "cannot end in .json"),
    (["replay", "{log}", "--out", "{log}"], "is the input"),
    (["replay", "{log}", "--out", "{side}"], "cannot end in .json"),
    (["replay", "{log}", "--out", "{link}"], "is the input"),
    (["replay", "{log}", "--out", "{d}/log.txt"], "is the input"),  # its sidecar: log.json
    (["replay", "{log}", "--out", "{d}"], "is a directory"),
    (["replay", "{log}", "--out", "{d}/missing/r.csv"], "does not exist"),
    (["replay", "{log}", "--out", "{exist_csv}/r.csv"], "is not a directory"),
    (["compare", "{log}", "--json", "{log}"], "is the input"),
    (["compare", "{log}", "--report", "{side}"], "is the input"),
    (["compare", "{log}", "--json", "{link}"], "is the input"),
    (["compare", "{log}", "--model", "{model}", "--json", "{model}"], "is the input"),
    (["compare", "{log}", "--json", "{d}/a.json", "--report", "{d}/a.json"], "is also --json"),
    (["compare", "{log}", "--json", "{exist_json}"], "exists already"),
    (["calibrate", "{log}", "--out", "{log}"], "is the input"),
    (["calibrate", "{log}", "--model", "{model}", "--out", "{model}"], "is the input"),
    (["calibrate", "{log}", "--out", "{d}/m.yaml", "--json", "{exist_json}"], "exists already"),
    (["calibrate", "{log}", "--out", "{d}/m.yaml", "--json", "{d}/missing/m.json"],
     "does not exist"),
    (["diagnose", "{log}", "--json", "{side}"], "is the input"),
    (["diagnose", "{log}", "--json", "{d}/d.json", "--report", "{link}"], "is the input"),
    (["diagnose", "{log}", "--json", "{exist_json}"], "exists already"),
    (["demo", "--log", "{log}", "--out", "{exist_csv}"], "is a file, not a directory"),
    (["demo", "--log", "{log}", "--out", "{d}/missing/demo"], "does not exist"),
    (["demo", "--out", "{d}/demo_exists"], "exists already"),
    (["export-minari", "{log}", "--dataset-id", "../../x-v0", "--root", "{d}/ds"], "dataset id"),
    (["export-minari", "{log}", "--dataset-id", "/abs/x-v0", "--root", "{d}/ds"], "dataset id"),
    (["export-minari", "{log}", "--dataset-id", "a\\b-v0", "--root", "{d}/ds"], "dataset id"),
    (["export-minari", "{log}", "--dataset-id", "softenvs/x", "--root", "{d}/ds"], "dataset id"),
]


@pytest.mark.parametrize("argv, words", REFUSED, ids=[" ".join(a[:1] + a[-2:]) for a, _ in REFUSED])
def test_refused_before_any_work_in_one_line_and_nothing_changes(work, no_work, capsys, argv,
                                                                 words):
    (work / "demo_exists").mkdir()
    (work / "demo_exists" / "report.html").write_text("old report")
    names = {"log": work / "log.csv", "side": work / "log.json", "model": work / "model.yaml",
             "link": work / "link.csv", "exist_csv": work / "exist.csv",
             "exist_json": work / "exist.json", "d": work}
    before = _snapshot(work)
    rc = main([a.format(**names) for a in argv])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.count("\n") == 1 and err.startswith("softenvs: error:") and words in err, err
    assert "Traceback" not in err
    assert _snapshot(work) == before  # byte-identical, nothing added (no temp files either)
    assert (work / "demo_exists" / "report.html").read_text() == "old report"
    assert not (work / "ds").exists() and not (work.parent / "x-v0").exists()


def test_force_replaces_an_existing_output(work):
    out = work / "exist.csv"
    assert main(["synth", "--commands", "3", "--out", str(out), "--force"]) == 0
    assert len(load_log(out)) > 3 and json.loads((work / "exist.json").read_text())["roles"]
    js = work / "c.json"
    js.write_text("old")
    assert main(["compare", str(work / "log.csv"), "--json", str(js), "--force"]) == 0
    assert json.loads(js.read_text())["rmse_mm"] >= 0
    assert not [p for p in work.iterdir() if ".tmp" in p.name]


def test_replay_keeps_the_extension_given(work):
    before = _snapshot(work)
    assert main(["replay", str(work / "log.csv"), "--out", str(work / "sim.txt")]) == 0
    new = set(_snapshot(work)) - set(before)
    assert new == {"sim.txt", "sim.json"}  # exactly the given name, the sidecar beside it
    assert _snapshot(work)["log.csv"] == before["log.csv"]
    sim, meas = load_log(work / "sim.txt"), load_log(work / "log.csv")
    np.testing.assert_allclose(sim.u, meas.u)
    assert json.loads((work / "sim.json").read_text())["format"] == "softenvs-log/1"


def test_robot_log_under_another_extension_loads_back(tmp_path):
    from softenvs.loop import adapter_for

    out = tmp_path / "paul.dat"
    assert main(["synth", "--env", "PaulSegment-v0", "--commands", "3", "--out", str(out)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["paul.dat", "paul.json"]
    log = adapter_for("PaulSegment-v0").load_log(out)
    assert len(log) == 6


def test_a_crash_mid_write_leaves_the_old_files(work, monkeypatch):
    log = load_log(work / "log.csv")
    before = _snapshot(work)

    def fail(*a, **k):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr("softenvs.logs.json.dumps", fail)  # after the CSV, before the sidecar
    with pytest.raises(RuntimeError):
        log.save(work / "exist.csv")
    with pytest.raises(RuntimeError):
        log.save(work / "log.csv")
    assert _snapshot(work) == before  # neither file of either log replaced, no temp left
    monkeypatch.undo()
    target = work / "exist.json"
    with pytest.raises(RuntimeError):
        with atomic_paths(target) as tmp:
            tmp.write_text("half of a")
            raise RuntimeError("killed")
    assert _snapshot(work) == before


def test_a_crash_in_a_cli_writer_leaves_the_old_report(work, monkeypatch):
    rep = work / "r.html"
    rep.write_text("old report")

    def fail(*a, **k):
        raise RuntimeError("power cut")

    monkeypatch.setattr(outputs.os, "fsync", fail)  # the new report is in its temp file by now
    try:
        rc = main(["compare", str(work / "log.csv"), "--report", str(rep), "--force"])
    except RuntimeError:
        rc = None
    assert rc != 0
    assert rep.read_text() == "old report"
    assert not [p for p in work.iterdir() if ".tmp" in p.name]


def test_plan_outputs_checks_and_creates_nothing(tmp_path, monkeypatch):
    inp = tmp_path / "in.csv"
    inp.write_text("x")
    (tmp_path / "sym.csv").symlink_to(inp)
    with pytest.raises(OutputError, match="is the input"):
        plan_outputs([("--out", tmp_path / "sym.csv")], [inp])
    with pytest.raises(OutputError, match="is also --a"):
        plan_outputs([("--a", tmp_path / "o.csv"), ("--b", tmp_path / "sub" / ".." / "o.csv")])
    with pytest.raises(OutputError, match="exists already"):
        plan_outputs([("--out", inp)])
    assert plan_outputs([("--out", inp)], force=True) == [inp.resolve()]
    got = plan_outputs(log_outputs("--out", tmp_path / "new" / "x.csv"), [],
                       new_dirs=[tmp_path / "new"])
    assert [p.name for p in got] == ["x.csv", "x.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in.csv", "sym.csv"]  # nothing created
    ro = tmp_path / "ro"
    ro.mkdir()
    real_access = os.access
    monkeypatch.setattr(outputs.os, "access",
                        lambda p, m: False if str(p) == str(ro.resolve()) else real_access(p, m))
    with pytest.raises(OutputError, match="is not writable"):
        plan_outputs([("--json", ro / "a.json")])


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only directories")
def test_unwritable_directory_is_refused_by_the_cli(work, no_work, capsys):
    ro = work / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        assert main(["replay", str(work / "log.csv"), "--out", str(ro / "r.csv")]) == 2
    finally:
        ro.chmod(0o700)
    assert "is not writable" in capsys.readouterr().err


def test_export_minari_force_replaces_only_when_complete(work, capsys):
    from softenvs.minari_io import read_log

    args = ["export-minari", str(work / "log.csv"), "--dataset-id", "softenvs/t-v0", "--root",
            str(work / "ds")]
    assert main(args) == 0
    assert main(args) == 2 and "already exists" in capsys.readouterr().err
    assert main(args + ["--commands-per-episode", "1", "--force"]) == 0
    assert len(read_log("softenvs/t-v0", root=work / "ds")) == len(load_log(work / "log.csv"))
    assert sorted(p.name for p in (work / "ds").iterdir()) == ["softenvs"]  # no scratch left
    from softenvs.minari_io import load_dataset

    ds = load_dataset("softenvs/t-v0", root=work / "ds")  # the new one replaced the old
    assert json.loads(ds.storage.metadata["softenvs_log"])["commands_per_episode"] == 1


def test_a_write_error_is_one_line_and_leaves_no_temp(work, monkeypatch):
    def full(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(outputs.os, "replace", full)
    with pytest.raises(OutputError, match="No space left on device"):
        outputs.write_text(work / "exist.json", "new")
    assert (work / "exist.json").read_text() == '{"keep": true}'
    assert not [p for p in work.iterdir() if ".tmp" in p.name]
