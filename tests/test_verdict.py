"""The diagnosis verdict (softenvs.verdict): statistics on synthetic arrays, then end to end on
small synthetic flagship logs whose hidden effect is absent, in the library (creep), or outside it
(a rigid mount shift at a known time, a periodic supply pulsation)."""

import json
import re

import numpy as np
import pytest
from scipy.signal import lombscargle

from softenvs import verdict as V
from softenvs.envs.base import parse_effects
from softenvs.logs import Log
from softenvs.replay import ROLES, protocol_commands, protocol_timeline, replay, synth
from softenvs.robots.pneumatic.spec import RobotSpec
from softenvs.sim.simulator import Simulator

HOLD, DT = 6, 0.5  # the synth protocol: 6 samples of 0.5 s per command


def _arrays(B=80, seed=0, nu=4, jitter=0.0):
    rng = np.random.default_rng(seed)
    blocks = np.repeat(np.arange(B), HOLD)
    t = np.arange(len(blocks)) * DT
    if jitter:
        t = t + rng.uniform(-jitter, jitter, len(t))
    U = rng.uniform(0, 1, (B, nu))
    return rng, blocks, t, U[blocks], U


# ----------------------------------------------------------------------- improvements
def test_bootstrap_interval_is_over_whole_commands_and_decides_significance():
    rng, blocks, t, u, _ = _arrays()
    held = blocks >= 64
    base = rng.normal(0, 1, (len(t), 3))
    better = 0.5 * base
    # better on half the held-out commands, worse on the other half: no decided improvement
    mixed = np.where((blocks % 2 == 0)[:, None], 0.6 * base, 1.35 * base)
    out = V.improvements(base, {"same": base.copy(), "better": better, "mixed": mixed},
                         blocks, held)
    assert out["same"]["ci95"] == [0.0, 0.0] and not out["same"]["significant"]
    assert out["better"]["improvement"] == pytest.approx(0.5)
    assert out["better"]["significant"] and out["better"]["ci95"][0] == pytest.approx(0.5)
    lo, hi = out["mixed"]["ci95"]
    assert lo < out["mixed"]["improvement"] < hi and lo < 0 < hi
    assert not out["mixed"]["significant"]


def test_undecided_ranking_when_the_top_two_are_indistinguishable():
    rng, blocks, t, u, _ = _arrays()
    held = blocks >= 64
    base = rng.normal(0, 1, (len(t), 3))
    c1 = 0.5 * base + rng.normal(0, 0.05, base.shape)
    c2 = 0.5 * base + rng.normal(0, 0.05, base.shape)
    res = V.assess(base, blocks, held, t, u, 0.1, {"a": c1, "b": c2})
    v = res["verdict"]
    assert v["ranking_decided"] is False
    lo, hi = v["top_two_difference_ci95"]
    assert lo <= 0 <= hi
    assert "undecided between a and b" in v["text"]
    res = V.assess(base, blocks, held, t, u, 0.1, {"a": 0.5 * base, "b": 0.9 * base})
    assert res["verdict"]["ranking_decided"] is True


# ---------------------------------------------------------------------- structure tests
def test_lomb_scargle_power_is_scipys_on_uneven_samples():
    rng = np.random.default_rng(3)
    t = np.sort(rng.uniform(0, 240, 400))
    y = np.sin(2 * np.pi * t / 17) + rng.normal(0, 1, len(t))
    y -= y.mean()
    f = np.linspace(0.01, 0.8, 300)
    np.testing.assert_allclose(V.ls_power(t, y, f), lombscargle(t, y, 2 * np.pi * f),
                               rtol=1e-9, atol=1e-9)


def test_white_residual_has_no_significant_structure():
    rng, blocks, t, u, _ = _arrays(seed=1)
    r = rng.normal(0, 0.1, (len(t), 6))
    s = V.structure(r, blocks, t, u, above_noise=True, position=u[:, :3], position_name="tip")
    assert s["significant"] == [], {k: s[k]["p"] for k in V.SYSTEMATIC + V.DESCRIPTIVE}


def test_change_point_is_located_within_one_hold():
    rng, blocks, t, u, _ = _arrays(seed=2)
    T = t[52 * HOLD + 2]  # mid-hold
    r = rng.normal(0, 0.1, (len(t), 6))
    r[t >= T] += [0.08, -0.05, 0.0, 0.03, 0.0, 0.0]
    cp = V.change_point(r, blocks, t)
    assert cp["significant"] and cp["p"] < V.ALPHA
    assert abs(cp["t_s"] - T) <= HOLD * DT
    assert not cp["gradual"]
    assert f"change point at t = {cp['t_s']:.1f} s" in V.describe(
        V.structure(r, blocks, t, u, above_noise=True), "mm")


def test_linear_trend_is_reported_as_a_trend_not_a_step():
    rng, blocks, t, u, _ = _arrays(seed=4)
    r = rng.normal(0, 0.1, (len(t), 3))
    r[:, 0] += 0.2 * (t - t.mean()) / np.ptp(t)
    cp = V.change_point(r, blocks, t)
    assert cp["significant"] and cp["gradual"]
    assert "trends with time" in V.describe({"change_point": cp}, "mm")


def test_period_found_on_uneven_times_within_ten_percent():
    rng, blocks, t, u, U = _arrays(seed=5, jitter=0.15)
    P = 37.0
    r = rng.normal(0, 0.1, (len(t), 6))
    r[:, 2] += 0.05 * np.sin(2 * np.pi * t / P) * (1 + U[blocks, 0])  # command-modulated
    per = V.periodicity(r, blocks, t, names=[f"c{i}" for i in range(6)])
    assert per["significant"] and per["p"] < V.ALPHA
    assert abs(per["period_s"] - P) <= 0.1 * P
    assert per["component"] == "c2"


def test_hold_locked_pattern_is_not_a_period():
    """Every hold decays the same way (a protocol rhythm, e.g. creep): block permutation keeps
    it in the null, so it is not reported as periodic in time."""
    rng, blocks, t, u, U = _arrays(seed=6)
    since = np.tile(np.arange(HOLD), len(U))
    r = rng.normal(0, 0.05, (len(t), 3))
    r += (U[blocks, :3] - 0.5) * np.exp(-since / 1.5)[:, None]
    per = V.periodicity(r, blocks, t)
    assert not per["significant"], per


def test_dependence_on_a_command_product_is_named():
    rng, blocks, t, u, U = _arrays(seed=7)
    r = rng.normal(0, 0.1, (len(t), 6))
    r[:, 1] += 0.15 * (U[blocks, 0] * U[blocks, 2] - 0.25)
    dep = V.dependence(r, blocks, u, names=[f"c{i}" for i in range(6)])
    assert dep["significant"] and dep["tests"] == 6 * (4 + 10)
    assert dep["strongest"][0]["component"] == "c1"
    assert dep["strongest"][0]["feature"] in ("u1*u3", "u1", "u3")


def test_heteroscedasticity_and_worst_region():
    rng, blocks, t, u, U = _arrays(seed=8)
    scale = 0.05 + 0.3 * np.linalg.norm(u, axis=1)
    r = rng.normal(0, 1, (len(t), 3)) * scale[:, None]
    het = V.heteroscedasticity(r, blocks, u)
    assert het["significant"] and het["spearman_rho"] > 0.3
    assert het["rms_ratio_top_vs_bottom_third"] > 1.3
    pos = np.column_stack([u[:, 0], u[:, 1], 0 * u[:, 0]])
    r2 = rng.normal(0, 0.1, (len(t), 3))
    r2[(u[:, 0] > 2 / 3) & (u[:, 1] > 2 / 3)] *= 4
    wr = V.worst_region(r2, blocks, pos, "tip", "mm")
    assert wr["significant"] and wr["ratio_to_log"] > 1.5
    assert wr["ranges"]["x"][0] > 0.5 and wr["ranges"]["y"][0] > 0.5


# ---------------------------------------------------------------------- verdict kinds
def test_verdict_kinds_on_arrays():
    rng, blocks, t, u, _ = _arrays(seed=9)
    held = blocks >= 64
    noise = rng.normal(0, 0.1 / np.sqrt(3), (len(t), 3))  # RMS 0.1 = the floor
    step = np.where((t >= 150.5)[:, None], [0.3, 0.0, 0.0], [0.0, 0.0, 0.0])
    lin = 0.4 * (u[:, :3] - 0.5)  # what a library candidate can remove

    def kind(base, cands):
        return V.assess(base, blocks, held, t, u, 0.1, cands)["verdict"]

    v = kind(noise, {"a": noise * 1.0})
    assert v["kind"] == "explained" and v["effects"] == [] and v["remaining_over_floor"] < 1.5
    v = kind(noise + lin, {"a": noise + 0.02 * lin, "b": noise + lin})
    assert v["kind"] == "effect" and v["effects"][0] == "a"
    v = kind(noise + lin + step, {"a": noise + step, "b": noise + lin + step})
    assert v["kind"] == "partial" and v["effects"] == ["a"]
    assert "change point at t = 15" in v["text"]
    v = kind(noise + step, {"a": noise + step, "b": 1.01 * (noise + step)})
    assert v["kind"] == "unexplained" and v["effects"] == []
    assert v["remaining_over_floor"] > 1.5 and "change point" in v["text"]


def test_attach_keeps_the_documents_keys_and_is_json():
    rng, blocks, t, u, _ = _arrays(seed=10)
    held = blocks >= 64
    base = rng.normal(0, 1, (len(t), 3))
    doc = {"env": "x", "ranking": [{"effect": "a", "improvement": 0.5},
                                   {"effect": "b", "improvement": 0.0}]}
    V.attach(doc, V.assess(base, blocks, held, t, u, 0.1, {"a": 0.5 * base, "b": base}))
    json.dumps(doc, allow_nan=False)
    assert set(doc) == {"env", "ranking", "verdict"}
    assert list(doc["verdict"])[:4] == ["kind", "effects", "remaining_over_floor", "text"]
    assert doc["verdict"]["test"] == V.TEST and "lower bound is > 0" in V.TEST
    assert doc["ranking"][0]["improvement_ci95"][0] > 0.4
    assert doc["ranking"][0]["improvement_significant"] is True
    assert doc["ranking"][1]["improvement_significant"] is False


# ------------------------------------------------------------ end to end, flagship logs
ROBOT = RobotSpec()
ENV = "SoftPneumatic2Seg-v0"
N_CMD = 50
OLD_KEYS = {"env", "log", "baseline", "noise_floor_mm", "ranking", "considered"}


def _synth(effects, seed):
    return synth(Simulator(ROBOT, parse_effects(effects, ROBOT)), ENV, N_CMD, seed)


def mount_shift_log(seed=3, frac=0.55, shift=(0.8, -0.5, 0.3), angle=0.01):
    """Nominal log, then every position rigidly moved (rotation about x + offset, mm) from a
    sample in the middle of a hold on: the robot knocked on its mount. Returns (log, T)."""
    log = _synth([], seed)
    idx = log.command_index()
    j = int(np.nonzero(idx == int(round(frac * idx.max())))[0][3])
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    for p in log.pos.values():
        p[j:] = p[j:] @ R.T + np.asarray(shift)
    return log, float(log.t[j])


def pulsation_log(seed=4, period=23.0, amp=0.06):
    """The simulator sees pressures x (1 + amp sin(2 pi t / period)); the log records the
    nominal commands (a pulsating supply). Returns (log, period)."""
    rng = np.random.default_rng(seed)
    t, u = protocol_timeline(protocol_commands(ROBOT.n_segments, N_CMD, ROBOT.p_max, rng))
    seen = np.clip(u * (1 + amp * np.sin(2 * np.pi * t / period))[:, None], 0, ROBOT.p_max)
    pos = replay(Simulator(ROBOT, []), t, seen, rng, noise=True)
    return Log(t, u, {r: pos[:, i] for i, r in enumerate(ROLES[pos.shape[1]])},
               {"env": ENV, "source": "test pulsation"}), period


@pytest.fixture(scope="module")
def diagnosed():
    from softenvs.diagnose import diagnose

    cache = {}

    def get(name):
        if name not in cache:
            if name == "none":
                log, truth = _synth([], 1), None
            elif name == "creep":
                log, truth = _synth(["creep"], 2), None
            elif name == "mount":
                log, truth = mount_shift_log()
            else:
                log, truth = pulsation_log()
            # creep: the library's answer; drift: its closest rival for time structure
            cands = ["creep", "drift"] if name in ("none", "creep") else ["drift"]
            doc, extras = diagnose(log, ENV, ROBOT, candidates=cands)
            cache[name] = (log, truth, doc, extras)
        return cache[name]

    return get


def test_e2e_nothing_hidden_is_explained(diagnosed, capsys):
    from softenvs.cli import _print_ranking

    _, _, doc, _ = diagnosed("none")
    v = doc["verdict"]
    print(f"measured: nothing hidden -> {v['kind']}, {v['remaining_over_floor']:.2f} x floor")
    assert v["kind"] == "explained", v["text"]
    assert v["effects"] == [] and v["remaining_over_floor"] <= V.WITHIN
    assert set(doc) == OLD_KEYS | {"verdict"}
    assert {"effect", "heldout_rmse_mm", "improvement", "evidence", "improvement_ci95"} \
        <= set(doc["ranking"][0])
    json.dumps(doc, allow_nan=False)
    _print_ranking(doc)
    assert "verdict: explained: Nothing to add" in capsys.readouterr().out


def test_e2e_hidden_creep_is_an_effect_and_the_report_shows_the_verdict(diagnosed, tmp_path):
    from softenvs.cli import diagnose_report

    log, _, doc, extras = diagnosed("creep")
    v = doc["verdict"]
    print(f"measured: creep -> {v['kind']} {v['effects']}, {v['remaining_over_floor']:.2f} x "
          f"floor, CI {doc['ranking'][0]['improvement_ci95']}")
    assert v["kind"] == "effect" and v["effects"][0] == "creep", v["text"]
    top = doc["ranking"][0]
    assert top["effect"] == "creep" and top["improvement_ci95"][0] > 0
    out = tmp_path / "r.html"
    diagnose_report(log, doc, extras, ROBOT, "creep.csv", ENV, out)
    html = out.read_text()
    assert html.index("<b>effect</b>") < html.index("<h2>ranking</h2>")
    assert "improvement_ci95" in html


def test_e2e_mount_shift_names_the_change_time(diagnosed):
    _, T, doc, _ = diagnosed("mount")
    v = doc["verdict"]
    assert v["kind"] in ("unexplained", "partial"), v["text"]
    m = re.search(r"change point at t = ([\d.]+) s", v["text"])
    assert m, v["text"]
    print(f"measured: mount shift -> {v['kind']}, change point {m.group(1)} s, truth {T} s")
    assert abs(float(m.group(1)) - T) <= HOLD * DT, (m.group(1), T)
    assert "split the log" in v["text"]


def test_e2e_supply_pulsation_names_the_period(diagnosed):
    _, P, doc, _ = diagnosed("pulse")
    v = doc["verdict"]
    assert v["kind"] in ("unexplained", "partial"), v["text"]
    m = re.search(r"periodic in time with period ([\d.]+) s", v["text"])
    assert m, v["text"]
    print(f"measured: pulsation -> {v['kind']}, period {m.group(1)} s, truth {P} s")
    assert abs(float(m.group(1)) - P) <= 0.1 * P, (m.group(1), P)


# ------------------------------------------------------- end to end, the channel loop (CLI)
def test_e2e_loop_cli_prints_and_reports_the_verdict(tmp_path, capsys):
    from softenvs.cli import main

    log, js, rep = tmp_path / "p.csv", tmp_path / "d.json", tmp_path / "d.html"
    assert main(["synth", "--env", "PaulSegment-v0", "--effects", "sensor_nonlinearity",
                 "--commands", "20", "--seed", "1", "--out", str(log)]) == 0
    assert main(["diagnose", str(log), "--env", "PaulSegment-v0", "--json", str(js),
                 "--report", str(rep)]) == 0
    d = json.loads(js.read_text())
    v = d["verdict"]
    print(f"measured: PAUL sensor_nonlinearity -> {v['kind']} {v['effects']}")
    assert v["kind"] == "effect" and v["effects"][0] == "sensor_nonlinearity", v["text"]
    assert v["floor"] == 1.0 and v["remaining_over_floor"] <= V.WITHIN  # noise units
    assert all(len(r["improvement_ci95"]) == 2 for r in d["ranking"])
    assert f"verdict: effect: {v['text']}" in capsys.readouterr().out
    html = rep.read_text()
    assert html.index("<b>effect</b>") < html.index("ranking (improvement")
