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
def test_single_hidden_effect_ranks_first_and_cuts_error(effect):
    doc, _ = diagnose(_log([effect]), ENV, ROBOT)
    top = doc["ranking"][0]
    assert top["effect"] == effect, doc["ranking"][:3]
    assert (top["improvement"] >= 0.5
            or top["heldout_rmse_mm"] <= 1.5 * doc["noise_floor_mm"]), top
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
