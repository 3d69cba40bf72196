import numpy as np
import pytest

from softenvs.effects import REGISTRY
from softenvs.robots.pneumatic.spec import RobotSpec
from softenvs.sim.simulator import Simulator


@pytest.fixture
def robot():
    return RobotSpec()


def make_sim(robot, effects=None, gravity=True):
    effs = [REGISTRY[n](robot, **(p or {})) for n, p in (effects or {}).items()]
    sim = Simulator(robot, effs)
    if not gravity:
        sim.model.opt.gravity[:] = 0.0
    return sim


def static_tips(sim, p, settle=2.0):
    sim.command(np.asarray(p, float))
    sim.advance(settle)
    return sim.measure(noise=False)


def pytest_collection_modifyitems(config, items):
    """Tests marked ``slow`` first (stable: collection order otherwise). Under pytest-xdist
    (``make test``: ``-n auto --dist worksteal``) the long tests then start while the many short
    ones are left to fill both workers at the end, instead of one long test running alone last."""
    items.sort(key=lambda it: it.get_closest_marker("slow") is None)
