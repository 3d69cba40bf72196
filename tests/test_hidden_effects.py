"""Proof on data with a hidden effect: diagnose names it and adding it cuts held-out error."""

import pytest

from softenvs.diagnose import candidates_for, diagnose
from softenvs.envs.base import parse_effects
from softenvs.replay import synth
from softenvs.robots.pneumatic.spec import RobotSpec
from softenvs.sim.simulator import Simulator

ROBOT = RobotSpec()
ENV = "SoftPneumatic2Seg-v0"


def _log(effects, seed=1, n=150):
    return synth(Simulator(ROBOT, parse_effects(effects, ROBOT)), ENV, n, seed)


@pytest.mark.slow
@pytest.mark.parametrize("effect", candidates_for(ROBOT))
def test_single_hidden_effect_ranks_first_cuts_error_and_is_the_verdict(effect):
    """Each of the nine hidden alone in a 150-command log: it ranks first, removes half the
    held-out error or reaches the noise, and the verdict is ``effect`` naming it first, within
    1.5 x the floor (for asymmetry, delay and stiffening only once diagnose's step 7 refits
    geometry and mounting with it)."""
    doc, _ = diagnose(_log([effect]), ENV, ROBOT)
    top = doc["ranking"][0]
    assert top["effect"] == effect, doc["ranking"][:3]
    assert (top["improvement"] >= 0.5
            or top["heldout_rmse_mm"] <= 1.5 * doc["noise_floor_mm"]), top
    v = doc["verdict"]
    print(f"measured: {effect} -> {v['kind']} {v['effects']}, "
          f"{v['remaining_over_floor']:.2f} x floor")
    assert v["kind"] == "effect" and v["effects"][0] == effect, v["text"]
    assert v["remaining_over_floor"] <= 1.5, v
    assert set(doc) == {"env", "log", "baseline", "noise_floor_mm", "ranking", "considered",
                        "verdict"}
    assert {c["effect"] for c in doc["considered"]} == set(candidates_for(ROBOT))


@pytest.mark.slow
def test_two_hidden_effects_are_both_in_the_top_three():
    """Creep and crosstalk hidden together, all nine candidates: both rank in the top three and
    the verdict names one of them first. Adding such effects one at a time (auto-calibration) is
    tests/test_auto_calibrate.py's (pairs) and bench/bench_auto_calibrate.py's (the triple)."""
    hidden = {"creep", "crosstalk"}
    doc, _ = diagnose(_log(sorted(hidden), seed=4), ENV, ROBOT)
    assert hidden <= {r["effect"] for r in doc["ranking"][:3]}, doc["ranking"][:4]
    assert doc["verdict"]["effects"][0] in hidden, doc["verdict"]


@pytest.mark.slow
def test_a_partial_verdict_is_confirmed_by_refitting_geometry_with_the_top_candidate():
    """Hidden chamber asymmetry: the baseline, fitted without it, bends geometry and mounting to
    absorb it, and the ranking's asymmetry fit (stiffness and gain scales only) stays above the
    noise with structure, a ``partial``. Step 7 refits asymmetry with every nominal parameter
    free and the verdict becomes ``effect`` at the floor; without step 7 it stays ``partial``.
    The ranking row keeps its own numbers and records the refit."""
    log = _log(["asymmetry"])
    cands = ["asymmetry", "payload"]
    plain, _ = diagnose(log, ENV, ROBOT, candidates=cands, confirm=False)
    assert plain["verdict"]["kind"] == "partial", plain["verdict"]["text"]
    assert "full_refit" not in plain["verdict"]
    doc, ex = diagnose(log, ENV, ROBOT, candidates=cands)
    v, top = doc["verdict"], doc["ranking"][0]
    print(f"measured: asymmetry ranking fit {top['heldout_rmse_mm']} mm, full refit "
          f"{top['full_refit']['heldout_rmse_mm']} mm, floor {doc['noise_floor_mm']} mm")
    assert v["kind"] == "effect" and v["effects"] == ["asymmetry"], v["text"]
    assert v["full_refit"]["asymmetry"]["used_by_verdict"] and "every nominal parameter" in v["text"]
    assert top["effect"] == "asymmetry" and top == {**plain["ranking"][0], "full_refit": top["full_refit"]}
    assert top["full_refit"]["heldout_rmse_mm"] <= 1.5 * doc["noise_floor_mm"] < top["heldout_rmse_mm"]
    assert set(ex["full_refit"]) == {"asymmetry"}
    assert ex["full_refit"]["asymmetry"].train_rmse_mm < ex["fits"]["asymmetry"].train_rmse_mm
