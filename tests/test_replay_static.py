"""The diagnosis's fast replay (softenvs.replay.replay_static) against the reference replay."""

import numpy as np
import pytest

from softenvs.envs.base import parse_effects
from softenvs.fit import FIT_TOL, apply_nominal, one_blas_thread
from softenvs.replay import replay, replay_static, synth
from softenvs.robots.pneumatic.spec import RobotSpec
from softenvs.sim.simulator import Simulator

ROBOT = RobotSpec()
LOG = synth(Simulator(ROBOT, parse_effects(["creep"], ROBOT)), "SoftPneumatic2Seg-v0", 20, 3)


@pytest.mark.parametrize("effects", [[], ["creep"], ["hysteresis", "delay", "drift"]])
def test_same_positions_as_replay_and_warm_starts_agree(effects):
    def sim(robot):
        return Simulator(robot, parse_effects(effects, robot) if effects else [])

    ref = replay(sim(ROBOT), LOG.t, LOG.u)
    pos, q = replay_static(sim(ROBOT), LOG.t, LOG.u)
    assert np.array_equal(pos, ref)
    assert q.shape == (len(LOG), sim(ROBOT).model.nq)
    again, _ = replay_static(sim(ROBOT), LOG.t, LOG.u, q)  # started at its own solution
    assert np.array_equal(again, ref)
    # nearby parameters (a finite-difference column): warm and cold solves agree
    r1 = apply_nominal(ROBOT, {"EI_scale_1": 1.001})
    cold, _ = replay_static(sim(r1), LOG.t, LOG.u, None, FIT_TOL)
    warm, _ = replay_static(sim(r1), LOG.t, LOG.u, q, FIT_TOL)
    assert np.abs(warm - cold).max() < 1e-7  # mm; the column itself moves the tips ~1e-2 mm
    assert np.abs(cold - ref).max() > 1e-4


def test_one_blas_thread_nests_and_keeps_results():
    a = np.random.default_rng(0).normal(size=(300, 8))
    s0 = np.linalg.svd(a, compute_uv=False)
    with one_blas_thread():
        with one_blas_thread():
            s1 = np.linalg.svd(a, compute_uv=False)
    assert np.allclose(s0, s1)
