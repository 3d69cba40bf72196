"""FiberSPA-v0 in the measurement loop: a hidden seed-004 effect is named by diagnose and fitted.

Logs come from softenvs.replay.synth (the random 0/1/2-chamber protocol the loop is proven on)
through the nominal FiberSPA module plus one effect, at its seed-004 value where the seed gives
one (spec.EFFECT_DEFAULTS), else the effect's default; every candidate the module supports is
tested. diagnose starts from the nominal model. Slow: about a minute each on an idle 2-core machine.
"""

import pytest

from softenvs.diagnose import candidates_for, diagnose
from softenvs.envs.base import parse_effects
from softenvs.registration import loop_robot
from softenvs.replay import synth
from softenvs.robots.fiber_spa.env import _with_seed_defaults
from softenvs.robots.fiber_spa.spec import EFFECT_DEFAULTS
from softenvs.sim.simulator import Simulator

ENV = "FiberSPA-v0"
ROBOT = loop_robot(ENV)


def test_loop_robot_is_the_fiber_module():
    assert ROBOT.name == "fiber_spa" and ROBOT.n_segments == 1 and ROBOT.p_max == 0.4
    assert "crosstalk" not in candidates_for(ROBOT)
    assert set(EFFECT_DEFAULTS) <= set(candidates_for(ROBOT))


@pytest.mark.slow
@pytest.mark.parametrize("effect", sorted(candidates_for(ROBOT)))
def test_hidden_seed_effect_ranks_first_and_cuts_error(effect):
    sim = Simulator(ROBOT, parse_effects(_with_seed_defaults([effect]), ROBOT))
    log = synth(sim, ENV, 100, 1)
    doc, _ = diagnose(log, ENV, ROBOT)
    top = doc["ranking"][0]
    assert top["effect"] == effect, doc["ranking"][:3]
    assert (top["improvement"] >= 0.5
            or top["heldout_rmse_mm"] <= 1.5 * doc["noise_floor_mm"]), (top, doc["baseline"])
