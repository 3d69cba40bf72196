"""Property tests over the input boundary (issue #13, item 4), with hypothesis.

Generated model files, sidecars, CSV logs (BOM, latin-1, ';' separators, duplicated and
non-monotone times, empty, one row, many columns, huge) and env arguments for every env. Each
example must end in a one-line ValueError or a valid result (finite observations / arrays),
within a bounded time, and leave its input files byte-identical. Example counts are bounded so
the file runs in well under 90 s on a loaded 2-core machine.
"""

import dataclasses
import hashlib
import json
import math
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import softenvs  # noqa: F401
from softenvs.logs import load_log
from softenvs.modelfile import load_model, save_model
from softenvs.registration import ENVS
from softenvs.replay import synth
from softenvs.robots.pneumatic import spec as pspec
from softenvs.sim.simulator import Measurement, Simulator
from softenvs.validate import field_range

SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                       HealthCheck.too_slow], derandomize=True)
MAX_S = 20.0  # an example slower than this counts as a hang


def digest(paths):
    return {str(p): hashlib.sha256(Path(p).read_bytes()).hexdigest() for p in paths
            if Path(p).is_file()}


def assert_one_line(exc, *names):
    msg = str(exc)
    assert msg and "\n" not in msg.strip(), msg
    assert any(n in msg for n in names), (names, msg)


weird = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6),
                  st.text(max_size=5), st.none(), st.booleans(),
                  st.lists(st.floats(-1, 1), max_size=3), st.just(1e308), st.just(-1e-300))


def in_range(f):
    r = field_range(f)
    lo, hi = r["lo"], r["hi"]
    if r["integer"]:
        return st.integers(int(lo), min(int(hi), 20))
    return st.floats(lo, hi).filter(lambda x: not (r["lo_open"] and x == lo))


def near_nominal(value):
    return st.floats(0.5, 2.0).map(lambda s: value * s)


@pytest.fixture(scope="module")
def nominal_doc(tmp_path_factory):
    p = save_model(tmp_path_factory.mktemp("m") / "m.yaml", "SoftPneumatic2Seg-v0",
                   pspec.RobotSpec(), Measurement(), [])
    return yaml.safe_load(p.read_text())


SEG_FIELDS = [f for f in dataclasses.fields(pspec.SegmentSpec) if field_range(f) and
              f.name != "chamber_offsets"]
ROB_FIELDS = [f for f in dataclasses.fields(pspec.RobotSpec) if field_range(f)]


@st.composite
def model_docs(draw, base):
    doc = json.loads(json.dumps(base))
    for f in draw(st.lists(st.sampled_from(ROB_FIELDS), max_size=3, unique_by=lambda f: f.name)):
        v = draw(st.one_of(weird, in_range(f), near_nominal(f.default)))
        doc["robot"][f.name] = min(v, 20) if f.name == "n_links" and isinstance(v, int) and not \
            isinstance(v, bool) and 0 < v <= 100 else v
    for seg in doc["robot"]["segments"]:
        for f in draw(st.lists(st.sampled_from(SEG_FIELDS), max_size=2, unique_by=lambda f: f.name)):
            seg[f.name] = draw(st.one_of(weird, in_range(f), near_nominal(f.default)))
    if draw(st.booleans()):
        doc["measurement"]["noise_m"] = draw(st.one_of(weird, st.floats(0, 0.01)))
    if draw(st.booleans()):
        doc["measurement"]["translation_m"] = draw(st.one_of(
            weird, st.lists(st.floats(-0.1, 0.1), min_size=3, max_size=3)))
    if draw(st.booleans()):
        doc["effects"] = {"creep": {"tau_s": draw(st.one_of(weird, st.floats(0.02, 10.0)))}}
    return doc


@settings(max_examples=30, **SETTINGS)
@given(data=st.data(), enc=st.sampled_from(["utf-8", "utf-8-sig", "latin-1"]))
def test_generated_model_files(nominal_doc, data, enc):
    doc = data.draw(model_docs(nominal_doc))
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "model.yaml"
        text = "# modèle\n" + yaml.safe_dump(doc, sort_keys=False)
        p.write_bytes(text.encode(enc) if enc != "utf-8-sig" else b"\xef\xbb\xbf" + text.encode())
        before = digest([p])
        t0 = time.monotonic()
        try:
            load_model(p)
            env = gym.make("SoftPneumatic2Seg-v0", model=str(p))
        except ValueError as e:
            assert_one_line(e, str(p))
            assert enc == "latin-1" or "not UTF-8" not in str(e)
        else:
            assert enc != "latin-1"
            obs, _ = env.reset(seed=0)
            assert np.all(np.isfinite(obs))
            for _ in range(2):
                obs, r, *_ = env.step(env.action_space.sample())
                assert np.all(np.isfinite(obs)) and math.isfinite(r)
        assert time.monotonic() - t0 < MAX_S
        assert digest([p]) == before


@pytest.fixture(scope="module")
def good_log(tmp_path_factory):
    r = pspec.RobotSpec()
    log = synth(Simulator(r, []), "SoftPneumatic2Seg-v0", 6, 0)
    p = log.save(tmp_path_factory.mktemp("log") / "log.csv")
    return p.read_bytes(), json.loads(p.with_suffix(".json").read_text())


json_values = st.recursive(st.one_of(st.none(), st.booleans(), st.integers(), st.floats(),
                                     st.text(max_size=8)),
                           lambda c: st.one_of(st.lists(c, max_size=3),
                                               st.dictionaries(st.text(max_size=6), c, max_size=3)),
                           max_leaves=8)


@st.composite
def sidecars(draw, base):
    kind = draw(st.sampled_from(["json", "mutated", "raw"]))
    if kind == "json":
        return json.dumps(draw(json_values))
    if kind == "raw":
        return draw(st.sampled_from(["", "{", "[]", "null", "\ufeff{}", "{\"env\": 1}"]))
    side = dict(base)
    for k in draw(st.lists(st.sampled_from(["format", "env", "units", "roles"]), max_size=3)):
        side[k] = draw(st.one_of(json_values, st.sampled_from(
            list(ENVS) + ["softenvs-log/1", "x"]), st.fixed_dictionaries(
                {"u": st.sampled_from(["bar", "kPa", "ms"]),
                 "positions": st.sampled_from(["mm", "m"])})))
    return json.dumps(side)


@settings(max_examples=40, **SETTINGS)
@given(data=st.data(), env=st.sampled_from([None, "SoftPneumatic2Seg-v0", "TrunkArm-v0"]))
def test_generated_sidecars(good_log, data, env):
    csv_bytes, base = good_log
    side = data.draw(sidecars(base))
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "l.csv"
        p.write_bytes(csv_bytes)
        p.with_suffix(".json").write_text(side, encoding="utf-8")
        before = digest([p, p.with_suffix(".json")])
        try:
            log = load_log(p, env=env)
        except ValueError as e:
            assert_one_line(e, str(p.with_suffix(".json")), str(p))
        else:
            assert isinstance(log.meta, dict)
            assert np.all(np.isfinite(log.u)) and np.all(np.isfinite(log.positions()))
            if env is not None and log.meta.get("env") is not None:
                assert log.meta["env"] == env
        assert digest([p, p.with_suffix(".json")]) == before


@st.composite
def csv_tables(draw):
    n_rows = draw(st.sampled_from([0, 1, 2, 5, 40, 3000]))
    n_u = draw(st.sampled_from([1, 3, 6]))
    extra = draw(st.sampled_from([0, 1, 50]))
    header = (["t_s"] + [f"u{i + 1}" for i in range(n_u)]
              + [f"tip_{a}_mm" for a in "xyz"] + [f"x{i}" for i in range(extra)])
    rng = np.random.default_rng(draw(st.integers(0, 2**16)))
    t = np.cumsum(rng.uniform(0.1, 1.0, n_rows))
    times = draw(st.sampled_from(["ok", "dup", "back"]))
    if n_rows > 2 and times == "dup":
        t[n_rows // 2] = t[n_rows // 2 - 1]
    elif n_rows > 2 and times == "back":
        t[n_rows // 2] = t[0] - 1
    data = np.column_stack([t, rng.uniform(0, 1.8, (n_rows, n_u)),
                            rng.normal(0, 5, (n_rows, 3 + extra))]) if n_rows else np.zeros((0, 1))
    cells = [[repr(float(v)) for v in row] for row in data]
    if n_rows and draw(st.booleans()):
        i, j = rng.integers(n_rows), rng.integers(len(header))
        cells[i][j] = draw(st.sampled_from(["nan", "inf", "", "abc", "1e999", "-0"]))
    sep = draw(st.sampled_from([",", ";", "\t"]))
    text = "\n".join([sep.join(header)] + [sep.join(r) for r in cells])
    if draw(st.booleans()):
        text = text.replace("\n", "\r\n")
    enc = draw(st.sampled_from(["utf-8", "bom", "latin-1-byte"]))
    raw = text.encode()
    if enc == "bom":
        raw = b"\xef\xbb\xbf" + raw
    elif enc == "latin-1-byte":
        raw = raw.replace(b"t_s", b"t_s\xb0", 1)
    return raw, enc


@settings(max_examples=40, **SETTINGS)
@given(table=csv_tables(), env=st.sampled_from(["SoftPneumatic2Seg-v0", "PaulSegment-v0",
                                                "TrunkArm-v0", "ScissorDTPM-v0"]))
def test_generated_csv_logs(table, env):
    from softenvs.loop import adapter_for

    raw, enc = table
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "g.csv"
        p.write_bytes(raw)
        before = digest([p])
        t0 = time.monotonic()
        loader = load_log if env == "SoftPneumatic2Seg-v0" else adapter_for(env).load_log
        try:
            log = loader(p)
        except ValueError as e:
            assert_one_line(e, str(p))
            if enc == "latin-1-byte":
                assert "not UTF-8" in str(e)
        else:
            assert enc != "latin-1-byte"
            assert np.all(np.isfinite(np.asarray(log.t))) and np.all(np.diff(log.t) > 0)
        assert time.monotonic() - t0 < MAX_S
        assert digest([p]) == before


def env_kwargs(env_id):
    kw = {"settle_time": st.one_of(weird, st.floats(1.0, 5.0)),
          "control_period": st.one_of(weird, st.floats(1e-3, 0.1)),
          "step_mode": st.sampled_from(["quasistatic", "dynamic", "bogus"]),
          "noise": st.one_of(st.booleans(), weird),
          "success_tolerance": st.one_of(weird, st.floats(1e-4, 0.1))}
    if env_id != "ScissorDTPM-v0":
        kw["n_links"] = st.one_of(weird, st.integers(2, 12), st.just(20000))
    return st.fixed_dictionaries({}, optional=kw)


@pytest.mark.parametrize("env_id", list(ENVS))
def test_generated_env_kwargs(env_id):
    @settings(max_examples=12, **SETTINGS)
    @given(kw=env_kwargs(env_id))
    def run(kw):
        t0 = time.monotonic()
        try:
            env = gym.make(env_id, **kw)
        except ValueError as e:
            assert_one_line(e, env_id, "step_mode", "n_links", "settle_time")
            return
        obs, _ = env.reset(seed=0)
        assert np.all(np.isfinite(obs))
        for _ in range(2):
            obs, r, *_ = env.step(env.action_space.sample())
            assert np.all(np.isfinite(obs)) and math.isfinite(r)
        env.close()
        assert time.monotonic() - t0 < MAX_S

    run()
