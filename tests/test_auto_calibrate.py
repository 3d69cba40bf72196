"""calibrate --effects auto (softenvs.autocal.forward_select): effects are added one at a time
while the verdict is ``effect`` / ``partial`` and the added effect's improvement is significant,
and the selection stops at ``explained``. The rule on stub diagnoses; logs with hidden effects
from our simulator and from the independent one (tests/foreign_sim.py, raw korn2026 EM format):
every hidden effect is added and nothing else (``RUNS``); a nominal log at the noise floor gets
nothing, the first round's verdict is explained; the channel loop through the CLI.

Each round of auto-calibration runs a whole diagnosis; to keep the file short every case tries
only the hidden effects plus the rivals that stand in for them (``CASES``: drift and asymmetry
for creep and hysteresis, creep and hysteresis for delay's first-sample error, creep and payload
for drift and stiffening, drift for the triple), not all nine candidates."""

import json

import numpy as np
import pytest

import foreign_sim  # noqa: E402  (tests/ is on sys.path: rootdir conftest)
from softenvs.autocal import ROUND_KEYS, forward_select, round_line
from softenvs.diagnose import auto_calibrate
from softenvs.envs.base import parse_effects
from softenvs.logs import load_log
from softenvs.replay import synth
from softenvs.robots.pneumatic.spec import RobotSpec
from softenvs.sim.simulator import Simulator

ROBOT = RobotSpec()
ENV = "SoftPneumatic2Seg-v0"
N_CMD, SEED = 100, 1

# hidden effects -> the candidates each round may try (the hidden ones and their rivals)
CASES = {
    ("creep", "hysteresis"): ["creep", "hysteresis", "drift", "asymmetry"],
    ("delay", "crosstalk"): ["delay", "crosstalk", "creep", "hysteresis"],
    ("drift", "stiffening"): ["drift", "stiffening", "creep", "payload"],
    ("creep", "hysteresis", "crosstalk"): ["creep", "hysteresis", "crosstalk", "drift"],
}


def _log(sim, hidden, n, seed, tmp_path):
    if sim == "ours":
        return synth(Simulator(ROBOT, parse_effects(list(hidden), ROBOT)), ENV, n, seed)
    return load_log(foreign_sim.make_log(tmp_path / "raw.csv", list(hidden), n, seed))


# ------------------------------------------------------------ the selection rule, on stubs
def _doc(kind, ranking, floor=0.1):
    eff = [r[0] for r in ranking if r[2][0] > 0][:1] if kind in ("effect", "partial") else []
    return {"noise_floor_mm": floor, "verdict": {"kind": kind, "effects": eff, "floor": floor},
            "ranking": [{"effect": n, "improvement": i, "improvement_ci95": ci}
                        for n, i, ci in ranking]}


def test_rounds_follow_the_verdict_and_stop_where_they_should():
    """Stub loop: the error is a number; each effect removes its share. Rounds add the
    verdict's top effect, stop at explained, at unexplained, and when the refit does not help."""
    docs = iter([_doc("partial", [("a", 0.6, [0.5, 0.7]), ("b", 0.2, [0.1, 0.3])]),
                 _doc("effect", [("b", 0.5, [0.3, 0.6])]), _doc("explained", [])])
    fit, rounds = forward_select(1.0, lambda f: next(docs), lambda f, n: f * 0.4, float)
    assert [r["added"] for r in rounds] == ["a", "b", None]
    assert [r["verdict"] for r in rounds] == ["partial", "effect", "explained"]
    assert rounds[0]["before"] == 1.0 and rounds[0]["after"] == pytest.approx(0.4)
    assert rounds[-1]["stop"].startswith("explained") and fit == pytest.approx(0.16)
    assert all(set(ROUND_KEYS) == set(r) for r in rounds)
    assert "round 1: verdict partial, + a (60 %, 95 % CI +50 ... +70 %)" in round_line(rounds[0])

    fit, rounds = forward_select(1.0, lambda f: _doc("unexplained", [("a", 0.01, [-0.1, 0.1])]),
                                 lambda f, n: pytest.fail("nothing may be fitted"), float)
    assert fit == 1.0 and len(rounds) == 1 and rounds[0]["stop"].startswith("unexplained")

    # significant in the diagnosis, but the full refit does not lower the error: not kept
    fit, rounds = forward_select(1.0, lambda f: _doc("effect", [("a", 0.3, [0.1, 0.5])]),
                                 lambda f, n: 0.99, float)
    assert fit == 1.0 and rounds[0]["kept"] is False and "does not fall" in rounds[0]["stop"]


def test_backward_step_drops_an_earlier_effect_the_later_ones_make_unneeded():
    """Stub loop, the fit a frozenset of effects: 'a' stands in for 'b' alone; once 'b' and 'c'
    are in, 'a' adds nothing, so round 3's backward step drops it (one refit per earlier effect,
    from the current fit); 'c' is kept because leaving it out raises the error."""
    err = {frozenset(): 1.0, frozenset("a"): 0.5, frozenset("ac"): 0.3, frozenset("abc"): 0.1,
           frozenset("bc"): 0.1005, frozenset("ab"): 0.4, frozenset("c"): 0.6, frozenset("b"): 0.5}
    da, dc, db = (_doc("partial", [("a", 0.5, [0.4, 0.6])]),
                  _doc("effect", [("c", 0.4, [0.3, 0.5])]),
                  _doc("effect", [("b", 0.6, [0.5, 0.7])]))
    docs = iter([da, dc, db, _doc("explained", [])])
    tried = []

    def without(f, n):
        tried.append((sorted(f), n))
        return f - {n}
    fit, rounds = forward_select(frozenset(), lambda f: next(docs), lambda f, n: f | {n},
                                 lambda f: err[f], fit_without=without)
    assert [r["added"] for r in rounds] == ["a", "c", "b", None]
    assert tried == [(["a", "c"], "a"), (["a", "b", "c"], "a"), (["b", "c"], "c")]
    assert rounds[1]["removed"] == [] and rounds[0]["removed"] == []
    assert rounds[2]["removed"] == [{"effect": "a", "before": 0.1, "after": 0.1005}]
    assert fit == frozenset("bc") and rounds[-1]["stop"].startswith("explained")
    assert "- a (held-out 0.1 -> 0.1005 mm without it)" in round_line(rounds[2])

    # a dropped effect named again by the verdict stops the selection instead of cycling
    docs = iter([da, dc, db, _doc("effect", [("a", 0.1, [0.05, 0.2])])])
    fit, rounds = forward_select(frozenset(), lambda f: next(docs), lambda f, n: f | {n},
                                 lambda f: err.get(f, 0.09), fit_without=without)
    assert fit == frozenset("bc") and "not added again" in rounds[-1]["stop"]


def test_a_round_reuses_the_current_fit_and_refuses_another_models():
    """diagnose(base=fit) takes the current model's fit as the baseline (auto-calibration's rounds
    do: their model is fitted already) and refuses a fit of another model or log."""
    from softenvs.diagnose import diagnose
    from softenvs.fit import fit_model

    log = _log("ours", ("creep",), 8, SEED, None)
    nominal = fit_model(log, ENV, ROBOT, {})
    doc, ex = diagnose(log, ENV, ROBOT, {}, candidates=["creep"], processes=1, base=nominal)
    assert ex["base"] is nominal and doc["baseline"]["heldout_rmse_mm"] == round(
        nominal.heldout_rmse_mm, 4)
    with pytest.raises(ValueError, match="another model or log"):
        diagnose(log, ENV, ROBOT, {"creep": {}}, candidates=["delay"], processes=1, base=nominal)
    with pytest.raises(ValueError, match="another model or log"):
        diagnose(log.subset(np.arange(len(log)) < 40), ENV, ROBOT, {}, candidates=["creep"],
                 processes=1, base=nominal)


# ------------------------------------------------------ hidden pairs and a triple, both sims
# every case of CASES (the pairs and the triple) on both simulators (their rounds: docs/loop.md,
# 'Several effects'); the triple is the longest: 5-10 min of CPU each
RUNS = [(sim, hidden) for hidden in CASES for sim in ("ours", "foreign")]


@pytest.mark.slow
@pytest.mark.parametrize("sim, hidden", RUNS, ids=lambda x: x if isinstance(x, str) else "+".join(x))
def test_auto_adds_every_hidden_effect_and_nothing_else(sim, hidden, tmp_path):
    log = _log(sim, hidden, N_CMD, SEED, tmp_path)
    fit, rounds = auto_calibrate(log, ENV, ROBOT, candidates=CASES[hidden], processes=1)
    for r in rounds:
        print(f"measured: {sim} {'+'.join(hidden)}: {round_line(r)}")
    kept = [r["added"] for r in rounds if r["kept"]]
    removed = [x["effect"] for r in rounds for x in r["removed"]]
    for x in removed:
        kept.remove(x)
    assert sorted(kept) == sorted(hidden), rounds
    assert sorted(e.name for e in fit.effects) == sorted(hidden)
    assert all(r["improvement_ci95"][0] > 0 for r in rounds if r["kept"])
    assert all(r["after"] < r["before"] for r in rounds if r["kept"])
    assert rounds[-1]["stop"], rounds[-1]


@pytest.mark.slow
@pytest.mark.parametrize("sim", ["ours", "foreign"])
def test_auto_adds_nothing_at_the_noise_floor(sim, tmp_path):
    """Nominal log (no hidden effect): the first round's verdict is explained, nothing added;
    candidates: every effect the cases above hide."""
    log = _log(sim, (), 50, SEED, tmp_path)
    cands = sorted({n for c in CASES for n in c})
    fit, rounds = auto_calibrate(log, ENV, ROBOT, candidates=cands, processes=1)
    print(f"measured: {sim} nominal: {round_line(rounds[0])}")
    assert len(rounds) == 1 and rounds[0]["verdict"] == "explained", rounds
    assert rounds[0]["added"] is None and fit.effects == []
    assert rounds[0]["before"] <= 1.5 * rounds[0]["noise_floor"]


# ------------------------------------------------------ the channel loop, through the CLI
def test_cli_auto_prints_each_round_and_saves_them(tmp_path, capsys):
    from softenvs.cli import main
    from softenvs.loop import adapter_for
    from softenvs.loop import model as lm

    log, js, out = tmp_path / "p.csv", tmp_path / "c.json", tmp_path / "m.yaml"
    assert main(["synth", "--env", "PaulSegment-v0", "--effects", "sensor_nonlinearity",
                 "--commands", "20", "--seed", "1", "--out", str(log)]) == 0
    capsys.readouterr()
    assert main(["calibrate", str(log), "--env", "PaulSegment-v0", "--effects", "auto",
                 "--out", str(out), "--json", str(js)]) == 0
    lines = capsys.readouterr().out.splitlines()
    d = json.loads(js.read_text())
    rounds = d["rounds"]
    print("measured: PAUL sensor_nonlinearity:", *[round_line(r) for r in rounds], sep="\n  ")
    assert [r["added"] for r in rounds if r["kept"]] == ["sensor_nonlinearity"], rounds
    assert rounds[-1]["verdict"] == "explained" and rounds[-1]["unit"] == "noise units"
    assert [ln for ln in lines if ln.startswith("round ")] == [round_line(r) for r in rounds]
    assert d["effects"] == ["sensor_nonlinearity"]
    _, effects, meta = lm.read(out, adapter_for("PaulSegment-v0"))
    assert list(effects) == ["sensor_nonlinearity"]
    assert np.isclose(meta["rounds"][0]["before"], rounds[0]["before"])
