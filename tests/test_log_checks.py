"""Logs that cannot come from the robot are refused before any fit (softenvs.logcheck, issue 16).

For each of the six envs, in its own command unit (bar, ms, kPa, us): commands above the range,
of the wrong sign / below it, a log that never actuates the robot, a channel that never moves,
clipping with --allow-out-of-range, and a well-formed synthetic log that passes. The CLI refuses
with exit 2, one stderr line naming file, row and column, and writes nothing. No fit runs here.
"""

import csv
import json
import shutil

import numpy as np
import pytest

from softenvs.cli import main
from softenvs.logcheck import check_log_commands, check_range, pneumatic_range
from softenvs.logs import LogError, load_log

ENVS = {  # env: (commands to synthesise, a value above the range, a value below it, rest row)
    "SoftPneumatic2Seg-v0": (6, 2.5, -0.3, 0.0),
    "SoftPneumatic1Seg-v0": (6, 2.5, -0.3, 0.0),
    "FiberSPA-v0": (6, 1.5, -0.1, 0.0),  # its range is [0, 0.4] bar, not the flagship's 1.8
    "PaulSegment-v0": (6, 1500.0, -1500.0, -1000.0),  # signed valve times: exhaust only
    "TrunkArm-v0": (6, 150.0, -20.0, 0.0),
    "ScissorDTPM-v0": (12, 1900.0, -1500.0, 1400.0),  # a pulse width: constant = still
}
UNITS = {"SoftPneumatic2Seg-v0": "bar", "SoftPneumatic1Seg-v0": "bar", "FiberSPA-v0": "bar",
         "PaulSegment-v0": "ms", "TrunkArm-v0": "kPa", "ScissorDTPM-v0": "us"}
FLAGSHIP = ("SoftPneumatic2Seg-v0", "SoftPneumatic1Seg-v0", "FiberSPA-v0")


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """A well-formed synthetic log of every env (CSV path)."""
    d = tmp_path_factory.mktemp("logs")
    out = {}
    for env, (n, *_) in ENVS.items():
        p = d / f"{env.split('-')[0]}.csv"
        assert main(["synth", "--env", env, "--commands", str(n), "--seed", "1",
                     "--out", str(p)]) == 0
        out[env] = p
    return out


def _table(path):
    rows = list(csv.reader(path.open()))
    return rows[0], rows[1:]


def _mutated(src, dst, fn):
    """Copy of the log at ``src`` (and its sidecar) whose command cells ``fn(u)`` edits in place:
    u (N, nu) float array of the u1..uN columns."""
    header, rows = _table(src)
    cols = [j for j, h in enumerate(header) if h[:1] == "u" and h[1:].isdigit()]
    u = np.array([[float(r[j]) for j in cols] for r in rows])
    fn(u)
    for r, row in zip(u, rows):
        for j, v in zip(cols, r):
            row[j] = repr(float(v))
    with dst.open("w", newline="") as f:
        csv.writer(f).writerows([header] + rows)
    if src.with_suffix(".json").is_file():
        shutil.copy(src.with_suffix(".json"), dst.with_suffix(".json"))
    return dst


def _load(env, path):
    """The log as the CLI loads it (range left to logcheck) and the env's CommandRange."""
    if env in FLAGSHIP:
        from softenvs.registration import loop_robot

        log = load_log(path, p_max=None)
        return log, pneumatic_range(loop_robot(env), log), None
    from softenvs.loop import adapter_for

    ad = adapter_for(env)
    return ad.load_log(path, check_range=False), ad.command_range(), ad


def _nominal(env, ad):
    if ad is not None:
        return ad.nominal
    from softenvs.fit import nominal_params
    from softenvs.registration import loop_robot

    return nominal_params(loop_robot(env))


def _refused(tmp_path, capsys, argv, match):
    """The CLI exits 2 with one stderr line matching ``match`` and writes none of its outputs."""
    flags = ["--out", "--json"] if argv[0] == "calibrate" else ["--json", "--report"]
    outs = [tmp_path / "out.yaml", tmp_path / "out.json"]
    rc = main(argv + [flags[0], str(outs[0]), flags[1], str(outs[1])])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err and match in err, err
    assert not any(p.exists() for p in outs)
    return err


@pytest.mark.parametrize("env", ENVS)
def test_well_formed_log_passes(env, logs):
    log, rng, ad = _load(env, logs[env])
    assert rng.unit == UNITS[env]
    u0 = log.u.copy()
    check_log_commands(logs[env], log, rng, _nominal(env, ad))  # range and excitation
    assert np.array_equal(log.u, u0)  # nothing clipped


@pytest.mark.parametrize("env", ENVS)
def test_commands_above_the_range_name_row_column_and_count(env, logs, tmp_path, capsys):
    _, high, _, _ = ENVS[env]

    def up(u):
        u[[3, 5], 0] = high

    bad = _mutated(logs[env], tmp_path / "high.csv", up)
    log, rng, _ = _load(env, bad)
    with pytest.raises(LogError) as ei:
        check_range(bad, log.u, rng)
    msg = str(ei.value)
    assert "\n" not in msg and str(bad) in msg
    assert f"row 5 column u1: {rng.what} {high:g} {UNITS[env]} outside {rng.text()}" in msg
    assert f"2 of {len(log)} rows out of range" in msg
    _refused(tmp_path, capsys, ["calibrate", str(bad), "--env", env], "row 5 column u1")


@pytest.mark.parametrize("env", ENVS)
def test_wrong_sign_or_below_the_range_is_refused(env, logs, tmp_path, capsys):
    _, _, low, _ = ENVS[env]
    bad = _mutated(logs[env], tmp_path / "low.csv", lambda u: u.__setitem__((2, -1), low))
    log, rng, _ = _load(env, bad)
    col = rng.names[-1]
    with pytest.raises(LogError, match=f"row 4 column {col}: .* outside") as ei:
        check_range(bad, log.u, rng)
    assert ("wrong sign" in str(ei.value)) == (rng.lo >= 0)  # PaulSegment's times are signed
    err = _refused(tmp_path, capsys, ["diagnose", str(bad), "--env", env], f"row 4 column {col}")
    assert f"1 of {len(log)} rows" in err


@pytest.mark.parametrize("env", ENVS)
def test_a_log_that_never_actuates_the_robot_is_refused(env, logs, tmp_path, capsys):
    rest = ENVS[env][3]
    bad = _mutated(logs[env], tmp_path / "rest.csv", lambda u: u.__setitem__(slice(None), rest))
    log, rng, ad = _load(env, bad)
    check_log_commands(bad, log, rng)  # in range: replay/compare (no fit) accept it
    with pytest.raises(LogError, match="no command column moves") as ei:
        check_log_commands(bad, log, rng, _nominal(env, ad))
    assert "no parameter can be identified" in str(ei.value)
    _refused(tmp_path, capsys, ["calibrate", str(bad), "--env", env], "no command column moves")


@pytest.mark.parametrize("env", ENVS)
def test_a_channel_that_never_moves_is_named_with_what_it_cannot_identify(env, logs, tmp_path,
                                                                          capsys, monkeypatch):
    """One warning line, and the fit goes ahead (a log of one segment at a time is normal)."""
    rest = ENVS[env][3]
    log0, rng, ad = _load(env, logs[env])
    # the flagship: segment 2 (u4..u6) idle; the others: the last channel
    idle = [3, 4, 5] if env == "SoftPneumatic2Seg-v0" else [len(rng.names) - 1]
    bad = _mutated(logs[env], tmp_path / "idle.csv",
                   lambda u: u.__setitem__((slice(None), idle), rest))
    log, _, _ = _load(env, bad)
    capsys.readouterr()
    check_log_commands(bad, log, rng, _nominal(env, ad))
    msg = capsys.readouterr().err
    names = ", ".join(rng.names[i] for i in idle)
    assert msg.count("\n") == 1 and msg.startswith("softenvs: warning:")
    assert f"{names} never move" in msg
    lost = {"SoftPneumatic2Seg-v0": "cannot be identified: EI_scale_2, gain_scale_2, "
                                    "length_scale_2, chamber_angle_2",
            "ScissorDTPM-v0": "cannot be identified: servo2_offset_deg"}
    assert lost.get(env, "only partly excited: ") in msg
    # the CLI warns once and goes on to the fit (stopped here before it runs)
    import softenvs.cli as cli
    import softenvs.loop.generic as generic

    def started(*a, **k):
        raise cli.UsageError("the fit started")

    monkeypatch.setattr(cli, "calibrate", started)
    monkeypatch.setattr(generic, "calibrate", started)
    rc = main(["calibrate", str(bad), "--env", env, "--out", str(tmp_path / "m.yaml")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("softenvs: warning:") == 1 and "the fit started" in err, err


@pytest.mark.parametrize("env", ENVS)
def test_allow_out_of_range_clips_with_one_warning(env, logs, tmp_path, capsys):
    _, high, low, _ = ENVS[env]

    def both(u):
        u[1, 0], u[2, -1] = high, low

    bad = _mutated(logs[env], tmp_path / "sat.csv", both)
    log, rng, _ = _load(env, bad)
    capsys.readouterr()
    check_log_commands(bad, log, rng, allow=True)
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "warning" in err and "row 3 column u1" in err
    assert "2 of" in err and "clipped" in err
    assert log.u[1, 0] == rng.hi and log.u[2, -1] == rng.lo
    assert log.u.min() >= rng.lo and log.u.max() <= rng.hi
    # the CLI: refused without the flag, replayed with the clipped commands with it
    sim = tmp_path / "sim.csv"
    assert main(["replay", str(bad), "--env", env, "--out", str(sim)]) == 2
    assert not sim.exists()
    capsys.readouterr()
    assert main(["replay", str(bad), "--env", env, "--out", str(sim),
                 "--allow-out-of-range"]) == 0
    err = capsys.readouterr().err
    assert err.count("softenvs: warning:") == 1 and "row 3 column u1" in err
    back, _, _ = _load(env, sim)
    np.testing.assert_allclose(back.u, log.u, atol=1e-5)


def test_the_range_comes_from_the_robot_and_korn_raw_columns_are_named_p(logs, tmp_path):
    from softenvs.logs import save_korn_raw
    from softenvs.robots.pneumatic.spec import RobotSpec

    assert pneumatic_range(RobotSpec().replace(p_max=1.2)).text() == "[0, 1.2] bar"
    log = load_log(logs["SoftPneumatic2Seg-v0"])
    log.u[4, 1] = 1.5  # inside the flagship's 1.8 bar, outside a model's 1.2 bar
    raw = save_korn_raw(log, tmp_path / "k.csv")
    back = load_log(raw, p_max=None)
    with pytest.raises(LogError, match=r"row 6 column p2: pressure 1.5 bar outside \[0, 1.2\]"):
        check_range(raw, back.u, pneumatic_range(RobotSpec().replace(p_max=1.2), back))


def test_demo_with_a_bad_log_writes_nothing(logs, tmp_path, capsys):
    bad = _mutated(logs["SoftPneumatic2Seg-v0"], tmp_path / "d.csv",
                   lambda u: u.__setitem__((slice(None), [0, 1, 2, 3, 4, 5]), 0.0))
    out = tmp_path / "demo"
    assert main(["demo", "--log", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no command column moves" in err
    assert not out.exists()


def test_sidecar_units_match_the_checked_unit(logs):
    """The unit the check states is the unit the env's logs are written in."""
    for env, p in logs.items():
        stated = json.loads(p.with_suffix(".json").read_text())["units"]["u"]
        assert stated.split()[0] in (UNITS[env], "PWM"), (env, stated)
        assert UNITS[env] in stated.split(), (env, stated)
        assert _load(env, p)[1].unit == UNITS[env]
