"""Time stamps as real logs have them (issue #12 item 5): repeated, coarse and uneven stamps,
and ``--period S`` timing the rows by their index (softenvs.timestamps)."""

import csv
import json
import math
import shutil

import numpy as np
import pytest

from softenvs.cli import main
from softenvs.logs import LogError, load_log
from softenvs.timestamps import UNEVEN_CV, check_time, examine

PERIOD_S = 0.5  # the flagship synth's sample period (softenvs.replay.protocol_timeline dt)


def _rewrite(src, dst, col, fn):
    """Copy the CSV log ``src`` (and its sidecar) to ``dst`` with column ``col`` = fn(t, row)."""
    with open(src, newline="") as f:
        rows = list(csv.reader(f))
    j = rows[0].index(col)
    for i, r in enumerate(rows[1:]):
        r[j] = repr(float(fn(float(r[j]), i)))
    with open(dst, "w", newline="") as f:
        csv.writer(f).writerows(rows)
    if src.with_suffix(".json").is_file():
        shutil.copy(src.with_suffix(".json"), dst.with_suffix(".json"))
    return dst


def _numbers(doc):
    """The numbers of a compare JSON (not the log's path), flattened in key order."""
    if isinstance(doc, dict):
        return [x for k in sorted(doc) if k not in ("log", "model") for x in _numbers(doc[k])]
    if isinstance(doc, list):
        return [x for v in doc for x in _numbers(v)]
    return [float(doc)] if isinstance(doc, (int, float)) and not isinstance(doc, bool) else []


def _compare(capsys, log, *extra, env=None):
    """(exit code, compare's numbers or None, stderr) of ``softenvs compare LOG``."""
    js = log.with_name(log.stem + f"_cmp{len(extra)}.json")
    argv = ["compare", str(log), "--json", str(js), "--force"] + (["--env", env] if env else [])
    rc = main(argv + list(extra))
    err = capsys.readouterr().err
    return rc, (_numbers(json.loads(js.read_text())) if rc == 0 else None), err


@pytest.fixture(scope="module")
def flagship(tmp_path_factory):
    d = tmp_path_factory.mktemp("ts")
    assert main(["synth", "--commands", "12", "--out", str(d / "log.csv")]) == 0
    assert main(["synth", "--commands", "12", "--format", "korn-raw",
                 "--out", str(d / "raw.csv")]) == 0
    return d


def test_examine_whole_seconds_and_uneven():
    t = np.floor(np.arange(30) * PERIOD_S / 1.5) * 1.0  # 3 rows per whole-second stamp
    ts = examine(t)
    assert ts.repeats and ts.coarse and ts.resolution_s == 1.0
    assert ts.rows_per_stamp == pytest.approx(3.0) and ts.first_repeat_row == 3
    assert "3.0 rows per stamp" in ts.describe() and "1 s resolution" in ts.describe()
    even = examine(np.arange(20) * 0.5)
    assert not (even.repeats or even.coarse or even.uneven) and even.resolution_s == 0.5
    jitter = examine(np.cumsum(np.r_[0, np.tile([0.3, 0.7], 10)]))
    assert jitter.uneven and jitter.step_cv > UNEVEN_CV and not jitter.repeats
    fine = examine(np.cumsum(np.r_[1.76e9, 0.5 + 1e-4 * np.sin(np.arange(40))]))  # unix, jitter
    assert fine.resolution_s is None and "regular" in fine.describe() and fine.as_dict()["text"]
    dup = examine(np.r_[0.0, 0.5, 0.5, 1.0, 1.5, 2.0])  # one duplicated row: not a coarse clock
    assert dup.repeats and not dup.coarse and dup.first_repeat_row == 4  # CSV row of index 2
    with pytest.raises(LogError, match="row 4, column 't_s': time does not increase"):
        check_time("x.csv", [0.0, 1.0, 0.5], "t_s", period=0.5, error=LogError)  # backwards: never
    t2, ts2 = check_time("x.csv", t, "t_s", period=0.5)
    np.testing.assert_array_equal(t2, np.arange(30) * 0.5)
    assert ts2.period_s == 0.5 and ts2.as_dict("t_s")["replaced_by_period"] is True


def test_whole_second_stamps_refused_then_timed_by_period(flagship, capsys):
    log = flagship / "log.csv"
    whole = _rewrite(log, flagship / "whole.csv", "t_s", lambda t, i: math.floor(t))
    before = whole.read_bytes()
    rc, _, err = _compare(capsys, whole)
    assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert "whole.csv" in err and "time stamps repeat" in err and "2.0 rows per stamp" in err
    assert "1 s resolution" in err and "--period" in err
    rc0, ref, err0 = _compare(capsys, log)
    assert rc0 == 0 and "softenvs:" not in err0
    rc1, got, err1 = _compare(capsys, whole, "--period", str(PERIOD_S))
    assert rc1 == 0 and len(got) == len(ref) > 4
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9)
    assert err1.count("softenvs: note:") == 1 and "replaced by the sample index x 0.5 s" in err1
    assert whole.read_bytes() == before  # the input is never rewritten
    lg = load_log(whole, period=PERIOD_S)
    np.testing.assert_array_equal(lg.t, np.arange(len(lg)) * PERIOD_S)
    ts = lg.meta["time_stamps"]
    assert ts["repeats"] and ts["coarse"] and ts["resolution_s"] == 1.0 and ts["period_s"] == 0.5
    from softenvs.diagnose import data_checks  # what diagnose's JSON and report show
    from softenvs.robots.pneumatic.spec import RobotSpec

    checks = data_checks(lg, RobotSpec())
    assert checks["time_stamps"]["replaced_by_period"] is True
    assert data_checks(load_log(log), RobotSpec())["time_stamps"]["replaced_by_period"] is False


def test_uneven_sampling_warns_in_one_line(flagship, capsys):
    uneven = _rewrite(flagship / "log.csv", flagship / "uneven.csv", "t_s",
                      lambda t, i: t + (0.2 if i % 2 else 0.0))
    rc, _, err = _compare(capsys, uneven)
    assert rc == 0
    lines = [ln for ln in err.splitlines() if ln.startswith("softenvs:")]
    assert len(lines) == 1 and lines[0].startswith("softenvs: warning:") and "uneven" in lines[0]


def test_backward_stamps_refused_even_with_period(flagship, capsys):
    back = _rewrite(flagship / "log.csv", flagship / "back.csv", "t_s",
                    lambda t, i: t - 5.0 if i == 10 else t)
    for extra in ([], ["--period", "0.5"]):
        rc, _, err = _compare(capsys, back, *extra)
        assert rc == 2 and err.count("\n") == 1 and "time does not increase" in err


def test_korn_raw_repeated_stamps(flagship, capsys):
    raw = flagship / "raw.csv"
    whole = _rewrite(raw, flagship / "raw_whole.csv", "time", lambda t, i: math.floor(t))
    rc, _, err = _compare(capsys, whole)
    assert rc == 2 and err.count("\n") == 1
    assert "column 'time'" in err and "time stamps repeat" in err and "--period" in err
    rc0, ref, _ = _compare(capsys, raw)
    rc1, got, err1 = _compare(capsys, whole, "--period", "0.5")
    assert rc0 == rc1 == 0
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9)
    assert "column 'time' replaced" in err1
    lg = load_log(whole, period=0.5)
    assert lg.meta["t0_unix_s"] == math.floor(load_log(raw).meta["t0_unix_s"])


def test_paul_log_repeated_stamps(tmp_path, capsys):
    log = tmp_path / "paul.csv"
    assert main(["synth", "--env", "PaulSegment-v0", "--commands", "8", "--out", str(log)]) == 0
    capsys.readouterr()
    coarse = _rewrite(log, tmp_path / "paul10.csv", "t_s", lambda t, i: 10 * math.floor(t / 10))
    rc, _, err = _compare(capsys, coarse, env="PaulSegment-v0")
    assert rc == 2 and err.count("\n") == 1 and "4.0 rows per stamp" in err
    assert "10 s resolution" in err and "--period" in err
    rc0, ref, _ = _compare(capsys, log, env="PaulSegment-v0")
    rc1, got, err1 = _compare(capsys, coarse, "--period", "2.5", env="PaulSegment-v0")
    assert rc0 == rc1 == 0
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9)
    assert err1.count("softenvs: note:") == 1


@pytest.mark.parametrize("bad", ["0", "-1", "nan", "inf", "abc"])
def test_bad_period_one_line_exit_2(flagship, capsys, bad):
    js = flagship / "never.json"
    assert main(["compare", str(flagship / "log.csv"), "--period", bad, "--json", str(js)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--period {bad}" in err and "seconds > 0" in err
    assert not js.exists()


def test_demo_period_needs_log(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path / "d"), "--period", "0.5"]) == 2
    assert "--log" in capsys.readouterr().err and not (tmp_path / "d").exists()


@pytest.mark.parametrize("env,n", [("SoftPneumatic2Seg-v0", 8), ("SoftPneumatic1Seg-v0", 8),
                                   ("FiberSPA-v0", 8), ("PaulSegment-v0", 8),
                                   ("TrunkArm-v0", 4), ("ScissorDTPM-v0", 12)])
def test_well_formed_logs_load_without_a_message(tmp_path, capsys, env, n):
    log = tmp_path / "ok.csv"
    assert main(["synth", "--env", env, "--commands", str(n), "--out", str(log)]) == 0
    capsys.readouterr()
    rc, nums, err = _compare(capsys, log, env=env)
    assert rc == 0 and nums and "softenvs:" not in err
