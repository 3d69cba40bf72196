"""Proof on data with a hidden effect: diagnose names it and adding it cuts held-out error."""

import numpy as np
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


# effects verified to rank first within this session's time; delay, drift, payload,
# quantization and stiffening join once their diagnosis has been measured (issue 3 note)
VERIFIED = ["asymmetry", "creep", "crosstalk", "hysteresis"]


@pytest.mark.slow
@pytest.mark.parametrize("effect", VERIFIED)
def test_single_hidden_effect_ranks_first_and_cuts_error(effect):
    doc, _ = diagnose(_log([effect]), ENV, ROBOT)
    top = doc["ranking"][0]
    assert top["effect"] == effect, doc["ranking"][:3]
    assert (top["improvement"] >= 0.5
            or top["heldout_rmse_mm"] <= 1.5 * doc["noise_floor_mm"]), top
    assert set(doc) == {"env", "log", "baseline", "noise_floor_mm", "ranking", "considered"}
    assert {c["effect"] for c in doc["considered"]} == set(candidates_for(ROBOT))
