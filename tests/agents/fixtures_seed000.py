"""Small synthetic logs shared by the agents tests (seed-000 protocol, simulator).

Imported by the test modules rather than named conftest.py: tests/test_*.py import the
top-level conftest by name, which a second conftest module on sys.path would shadow.
"""

import numpy as np
import pytest

from softenvs.envs.base import parse_effects
from softenvs.replay import synth
from softenvs.robots.pneumatic.spec import RobotSpec, one_segment
from softenvs.sim.simulator import Simulator


def make_sim(n_segments, effects):
    robot = RobotSpec() if n_segments == 2 else one_segment()
    return Simulator(robot, parse_effects(effects, robot))


@pytest.fixture(scope="session")
def log1():
    """Single segment with hysteresis, 120 commands."""
    return synth(make_sim(1, ["hysteresis"]), "SoftPneumatic1Seg-v0", 120, seed=0)


@pytest.fixture(scope="session")
def logs2():
    """Two segments with hysteresis and crosstalk: proximal-only, distal-only, both (80 each)."""
    sim = make_sim(2, ["hysteresis", "crosstalk"])
    return (synth(sim, "SoftPneumatic2Seg-v0", 80, seed=1, segments=[0]),
            synth(sim, "SoftPneumatic2Seg-v0", 80, seed=2, segments=[1]),
            synth(sim, "SoftPneumatic2Seg-v0", 80, seed=3))


@pytest.fixture
def rng():
    return np.random.default_rng(0)
