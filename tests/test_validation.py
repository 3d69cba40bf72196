"""Every number validated at the boundary (issue #13, item 3): env arguments, robot specs, model
files, sidecars, encodings, rig files, and the CLIs' one-line errors and crash logs."""

import json
import math
import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

import softenvs  # noqa: F401  (registers the envs)
from softenvs.cli import main
from softenvs.effects import REGISTRY
from softenvs.logs import LogError, load_log
from softenvs.modelfile import load_model, save_model
from softenvs.registration import ENVS
from softenvs.replay import synth
from softenvs.robots.pneumatic import spec as pspec
from softenvs.sim.simulator import Measurement, Simulator
from softenvs.validate import check_number

ALL_ENVS = list(ENVS)
N_LINKS_ENVS = ["SoftPneumatic2Seg-v0", "SoftPneumatic1Seg-v0", "PaulSegment-v0", "FiberSPA-v0",
                "TrunkArm-v0"]


def one_line(msg: str) -> bool:
    return "\n" not in msg.strip() and "Traceback" not in msg


def assert_names(msg, *parts):
    assert one_line(msg), msg
    for p in parts:
        assert p in msg, (p, msg)


# ---- env constructor arguments --------------------------------------------------------------
BAD_ARGS = [("settle_time", float("nan"), "(0, 3600] s"), ("settle_time", -1.0, "(0, 3600] s"),
            ("settle_time", 0, "(0, 3600] s"), ("settle_time", 1e9, "(0, 3600] s"),
            ("settle_time", "2", "(0, 3600] s"), ("control_period", 1e9, "(0, 10] s"),
            ("control_period", float("inf"), "(0, 10] s"), ("control_period", -0.05, "(0, 10] s"),
            ("success_tolerance", float("nan"), "(0, inf)"), ("success_tolerance", -1e-3, "(0, inf)"),
            ("noise", -1, "True or False"), ("noise", "yes", "True or False")]


@pytest.mark.parametrize("env_id", ALL_ENVS)
@pytest.mark.parametrize("arg,value,allowed", BAD_ARGS)
def test_bad_env_argument_is_one_line_naming_env_argument_value_and_range(env_id, arg, value,
                                                                          allowed):
    with pytest.raises(ValueError) as e:
        gym.make(env_id, **{arg: value})
    assert_names(str(e.value), env_id, f"{arg}={value!r}", allowed)


@pytest.mark.parametrize("env_id", N_LINKS_ENVS)
@pytest.mark.parametrize("value", [20000, 0, -3, 2.5, float("nan"), "5"])
def test_n_links_is_bounded(env_id, value):
    with pytest.raises(ValueError) as e:
        gym.make(env_id, n_links=value)
    assert_names(str(e.value), env_id, f"n_links={value!r}", "integers in [")


@pytest.mark.parametrize("env_id", N_LINKS_ENVS)
def test_n_links_at_the_upper_bound_builds_and_steps(env_id):
    env = gym.make(env_id, n_links=100)
    obs, _ = env.reset(seed=0)
    obs, *_ = env.step(env.action_space.sample())
    assert np.all(np.isfinite(obs))


@pytest.mark.parametrize("field,value", [("timestep", 0.0), ("p_max", -1.0), ("n_links", 20000),
                                         ("mount_roll", float("nan"))])
def test_robot_argument_spec_is_checked(field, value):
    robot = pspec.RobotSpec().replace(**{field: value})
    with pytest.raises(ValueError) as e:
        gym.make("SoftPneumatic2Seg-v0", robot=robot)
    assert_names(str(e.value), "SoftPneumatic2Seg-v0", f"robot.{field}=")


def test_negative_segment_stiffness_in_a_robot_spec():
    robot = pspec.RobotSpec().replace_segment(1, EI=-2.7e-4)
    with pytest.raises(ValueError) as e:
        gym.make("SoftPneumatic2Seg-v0", robot=robot)
    assert_names(str(e.value), "robot.segments[1].EI=-0.00027", "N m^2")


def test_check_number_range_text():
    with pytest.raises(ValueError, match=r"x: a=0 outside \(0, 1\] m"):
        check_number("x", "a", 0, 0, 1, "m", lo_open=True)
    with pytest.raises(ValueError, match="is not a number"):
        check_number("x", "a", True)
    assert check_number("x", "n", 5.0, 1, 9, integer=True) == 5


# ---- model files ----------------------------------------------------------------------------
@pytest.fixture
def model_doc(tmp_path):
    p = save_model(tmp_path / "good.yaml", "SoftPneumatic2Seg-v0", pspec.RobotSpec(),
                   Measurement(), [REGISTRY["creep"](pspec.RobotSpec())])
    return yaml.safe_load(p.read_text())


def _write(tmp_path, doc, name="bad.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(doc, sort_keys=False))
    return p


MODEL_MUTATIONS = [
    (lambda d: d["robot"]["segments"][0].update(EI=float("nan")), "robot.segments[0].EI=nan"),
    (lambda d: d["robot"]["segments"][1].update(EI=-1.0), "robot.segments[1].EI=-1.0"),
    (lambda d: d["robot"]["segments"][0].update(length=float("inf")), "robot.segments[0].length=inf"),
    (lambda d: d["robot"].update(n_links=20000), "robot.n_links=20000"),
    (lambda d: d["robot"].update(timestep=0.0), "robot.timestep=0.0"),
    (lambda d: d["robot"].update(p_max="high"), "robot.p_max='high'"),
    (lambda d: d["robot"].update(bogus=1), "unknown field(s) ['bogus']"),
    (lambda d: d["robot"].update(segments=[]), "robot.segments"),
    (lambda d: d["robot"]["segments"].__setitem__(0, [1, 2]), "robot.segments[0]"),
    (lambda d: d["measurement"].update(noise_m=-5e-5), "measurement.noise_m=-5e-05"),
    (lambda d: d["measurement"].update(translation_m=[0, float("nan"), 0]),
     "measurement.translation_m[1]=nan"),
    (lambda d: d["measurement"].update(rotvec_rad=[0, 0]), "measurement.rotvec_rad"),
    (lambda d: d["effects"]["creep"].update(tau_s=-1.0), "effects.creep: parameter 'tau_s'=-1.0"),
    (lambda d: d["effects"]["creep"].update(tau_s="slow"), "effects.creep: parameter 'tau_s'='slow'"),
    (lambda d: d["effects"].update(delay=[1, 2]), "effects.delay"),
    (lambda d: d["effects"].update(teleport={}), "effects.teleport"),
    (lambda d: d.update(env="NoSuchEnv-v9"), "env='NoSuchEnv-v9'"),
    (lambda d: d.update(provenance=[1, 2]), "'provenance' must be a mapping"),
]


@pytest.mark.parametrize("mutate,expect", MODEL_MUTATIONS)
def test_bad_model_file_value_is_one_line_naming_file_and_field(tmp_path, model_doc, mutate,
                                                                 expect):
    mutate(model_doc)
    p = _write(tmp_path, model_doc)
    with pytest.raises(ValueError) as e:
        load_model(p)
    assert_names(str(e.value), str(p), expect)
    with pytest.raises(ValueError) as e:
        gym.make("SoftPneumatic2Seg-v0", model=str(p))
    assert_names(str(e.value), str(p))


def test_model_file_with_bom_is_accepted_latin1_is_named(tmp_path, model_doc):
    p = tmp_path / "bom.yaml"
    p.write_bytes(b"\xef\xbb\xbf" + yaml.safe_dump(model_doc).encode())
    assert load_model(p)["env"] == "SoftPneumatic2Seg-v0"
    q = tmp_path / "latin.yaml"
    q.write_bytes(("# mod\xe8le\n" + yaml.safe_dump(model_doc)).encode("latin-1"))
    with pytest.raises(ValueError) as e:
        load_model(q)
    assert_names(str(e.value), str(q), "not UTF-8")


@pytest.fixture(scope="module")
def log_path(tmp_path_factory):
    r = pspec.RobotSpec()
    log = synth(Simulator(r, []), "SoftPneumatic2Seg-v0", 6, 0)
    return log.save(tmp_path_factory.mktemp("log") / "log.csv")


@pytest.mark.parametrize("mutate,expect", MODEL_MUTATIONS[:6] + MODEL_MUTATIONS[9:13])
def test_compare_with_a_bad_model_exits_2_with_one_line(tmp_path, model_doc, log_path, capsys,
                                                        mutate, expect):
    mutate(model_doc)
    p = _write(tmp_path, model_doc)
    rc = main(["compare", str(log_path), "--env", "SoftPneumatic2Seg-v0", "--model", str(p)])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and err.startswith("softenvs: error: "), err
    assert_names(err, str(p), expect)


# ---- sidecars and log encodings -------------------------------------------------------------
def _copy_log(src: Path, dst_dir: Path, side=None) -> Path:
    dst = dst_dir / "l.csv"
    dst.write_bytes(src.read_bytes())
    if side is not None:
        dst.with_suffix(".json").write_text(side if isinstance(side, str) else json.dumps(side))
    return dst


@pytest.mark.parametrize("side,expect", [
    ("[1, 2, 3]", "must hold a JSON object, got a JSON list"),
    ('"text"', "must hold a JSON object"),
    ("{not json", "invalid JSON sidecar"),
    ({"format": "other/9"}, "format='other/9'"),
    ({"env": "NoSuchEnv-v9"}, "env='NoSuchEnv-v9' is not a known env"),
    ({"units": {"u": "kPa"}}, "units.u='kPa' contradicts"),
    ({"units": {"positions": "m"}}, "units.positions='m' contradicts"),
    ({"units": "bar"}, "units must be a mapping"),
])
def test_bad_sidecar_is_one_line_naming_the_sidecar(tmp_path, log_path, side, expect):
    p = _copy_log(log_path, tmp_path, side)
    with pytest.raises(LogError) as e:
        load_log(p)
    assert_names(str(e.value), str(p.with_suffix(".json")), expect)


def test_sidecar_env_contradicting_env_argument(tmp_path, log_path, capsys):
    p = _copy_log(log_path, tmp_path, {"format": "softenvs-log/1", "env": "SoftPneumatic1Seg-v0"})
    with pytest.raises(LogError, match="contradicts SoftPneumatic2Seg-v0"):
        load_log(p, env="SoftPneumatic2Seg-v0")
    rc = main(["compare", str(p), "--env", "SoftPneumatic2Seg-v0"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1
    assert_names(err, "l.json", "env='SoftPneumatic1Seg-v0' contradicts SoftPneumatic2Seg-v0")


def test_log_sidecar_of_a_robot_log_with_other_units(tmp_path):
    from softenvs.loop import adapter_for

    ad = adapter_for("TrunkArm-v0")
    log = ad.synth(3, 0, None)
    p = log.save(tmp_path / "t.csv")
    side = json.loads(p.with_suffix(".json").read_text())
    side["units"]["u"] = "bar"
    p.with_suffix(".json").write_text(json.dumps(side))
    with pytest.raises(ValueError) as e:
        ad.load_log(p)
    assert_names(str(e.value), "t.json", "units.u='bar' contradicts", "kPa")


def test_latin1_log_names_the_file_and_bom_is_accepted(tmp_path, log_path, capsys):
    text = log_path.read_text()
    bom = tmp_path / "bom.csv"
    bom.write_bytes(b"\xef\xbb\xbf" + text.encode())
    assert len(load_log(bom)) == len(load_log(log_path))
    lat = tmp_path / "lat.csv"
    lat.write_bytes(text.replace("t_s", "t_s\xb5", 1).encode("latin-1"))
    with pytest.raises(LogError) as e:
        load_log(lat)
    assert_names(str(e.value), str(lat), "not UTF-8", "0xb5")
    rc = main(["compare", str(lat), "--env", "SoftPneumatic2Seg-v0"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and str(lat) in err


def test_semicolon_separated_log(tmp_path, log_path):
    p = tmp_path / "semi.csv"
    p.write_text(log_path.read_text().replace(",", ";"))
    with pytest.raises(LogError, match="separated by ';'"):
        load_log(p)


@pytest.mark.parametrize("env_id", ["PaulSegment-v0", "TrunkArm-v0", "ScissorDTPM-v0"])
def test_robot_log_latin1_and_bom(tmp_path, env_id):
    from softenvs.loop import adapter_for

    ad = adapter_for(env_id)
    p = ad.synth(3, 0, None).save(tmp_path / "r.csv")
    raw = p.read_bytes()
    p.write_bytes(b"\xef\xbb\xbf" + raw)
    assert len(ad.load_log(p).t) > 0
    p.write_bytes(raw.replace(b"t_s", b"t_s\xe9", 1))
    with pytest.raises(ValueError) as e:
        ad.load_log(p)
    assert_names(str(e.value), str(p), "not UTF-8")


# ---- rig files ------------------------------------------------------------------------------
RIG = """name: r
env: SoftPneumatic1Seg-v0
regulator: {port: /dev/null, channels: 3, min_bar: 0.0, max_bar: 1.8}
tracker: {port: /dev/null, base: 0A, tips: {distal_tip: 0B}}
"""


def test_rig_encodings_and_bounded_durations(tmp_path):
    from softenvs.hw.errors import RigError
    from softenvs.hw.rig import load_rig

    p = tmp_path / "rig.yaml"
    p.write_bytes(b"\xef\xbb\xbf" + RIG.encode())
    assert load_rig(p).name == "r"
    p.write_bytes(("# r\xe9glage\n" + RIG).encode("latin-1"))
    with pytest.raises(RigError) as e:
        load_rig(p)
    assert_names(str(e.value), str(p), "not UTF-8")
    p.write_text(RIG + "settle: {hold_s: 1.0e+9}\n")
    with pytest.raises(RigError) as e:
        load_rig(p)
    assert_names(str(e.value), str(p), "settle.hold_s", "at most 3600")
    p.write_text(RIG + "settle: {hold_s: .nan}\n")
    with pytest.raises(RigError, match="finite"):
        load_rig(p)


# ---- the CLIs: expected errors, crash logs --------------------------------------------------
def test_directory_as_log_is_one_line_exit_2(tmp_path, capsys):
    rc = main(["compare", str(tmp_path), "--env", "SoftPneumatic2Seg-v0"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and err.startswith("softenvs: error: "), err


def test_unexpected_error_writes_a_crash_log(tmp_path, log_path, capsys, monkeypatch):
    import softenvs.cli as cli

    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))

    def boom(*a, **k):
        raise RuntimeError("boom\nsecond line")

    monkeypatch.setattr(cli, "_sim_from", boom)
    rc = main(["compare", str(log_path), "--env", "SoftPneumatic2Seg-v0"])
    err = capsys.readouterr().err
    assert rc == 70
    assert err.count("\n") == 1, err
    m = re.fullmatch(r"softenvs: internal error: RuntimeError: boom \(traceback written to "
                     r"(.+)\)\n", err)
    assert m, err
    log = Path(m.group(1))
    assert log.is_file() and log.parent == tmp_path / "state" / "softenvs"
    body = log.read_text()
    assert "Traceback" in body and "RuntimeError: boom" in body and "compare" in body


def test_hw_cli_unexpected_error_writes_a_crash_log(tmp_path, capsys, monkeypatch):
    import softenvs.hw.cli as hcli

    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))

    def boom(a):
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr(hcli, "cmd_emulate", boom)
    rc = hcli.main(["emulate", str(tmp_path / "rig.yaml")])
    err = capsys.readouterr().err
    assert rc == 70 and err.count("\n") == 1, err
    assert err.startswith("softenvs-hw: internal error: ZeroDivisionError: division by zero "
                          "(traceback written to ")
    path = Path(err.split("traceback written to ")[1].rstrip(")\n"))
    assert path.is_file() and "Traceback" in path.read_text()


def test_hw_cli_value_error_is_one_line_exit_2(tmp_path, capsys, monkeypatch):
    import softenvs.hw.cli as hcli

    def bad(a):
        raise ValueError("x.yaml: settle_time=nan is not finite; allowed (0, 3600] s")

    monkeypatch.setattr(hcli, "cmd_emulate", bad)
    rc = hcli.main(["emulate", str(tmp_path / "rig.yaml")])
    err = capsys.readouterr().err
    assert rc == 2 and err == ("softenvs-hw: error: x.yaml: settle_time=nan is not finite; "
                               "allowed (0, 3600] s\n")


def test_validation_does_not_touch_step(monkeypatch):
    """Validation runs at construction only: env.step never calls into softenvs.validate."""
    import softenvs.validate as v

    env = gym.make("SoftPneumatic2Seg-v0")
    env.reset(seed=0)
    calls = []
    for name in ("check_number", "check_spec", "check_env_args"):
        monkeypatch.setattr(v, name, lambda *a, _n=name, **k: calls.append(_n))
    for _ in range(3):
        env.step(env.action_space.sample())
    assert calls == [] and math.isfinite(float(env.step(env.action_space.sample())[1]))
