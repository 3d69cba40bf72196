"""Seed 001 (PAUL, PaulSegment-v0): the two FFNNs and the P loop on inflation times."""

import numpy as np
import pytest
import torch

from softenvs.agents.common.base import NotFittedError, module_weights
from softenvs.agents.seed001 import (PaulController, ReferenceGenerator, StateEstimator,
                            inflation_rows, reachable_targets)
from softenvs.agents.seed001.bench import EFFECTS
from softenvs.robots.paul_segment.env import PaulSegmentEnv
from softenvs.robots.paul_segment.synth import synth

torch.set_num_threads(1)


@pytest.fixture(scope="module")
def log():
    return synth(250, seed=0, effects=EFFECTS)


@pytest.fixture(scope="module")
def nets(log):
    return (ReferenceGenerator(random_state=0).fit(log),
            StateEstimator(random_state=0).fit(log))


@pytest.fixture(scope="module")
def targets():
    return reachable_targets(20, seed=123, effects=EFFECTS)


def test_architecture_and_protocol_rows(log, nets):
    ref, est = nets
    assert len(inflation_rows(log)) == 250
    lin = [m for m in ref.net_ if isinstance(m, torch.nn.Linear)]
    assert [(m.in_features, m.out_features) for m in lin] == [(3, 25), (25, 3)]
    assert isinstance(ref.net_[1], torch.nn.Sigmoid) and isinstance(est.net_[1], torch.nn.ReLU)
    n = sum(len(ref.split_index_[k]) for k in ("train", "val", "test"))
    assert n == 250 and len(ref.split_index_["train"]) == 200  # 80/10/10
    assert ref.history_["epochs_run"] <= 1000


def test_save_load_roundtrip_with_provenance(tmp_path, nets, log):
    for est in nets:
        p = est.save(tmp_path / f"{type(est).__name__}.pt")
        back = type(est).load(p)
        X = log.pos["tip"][1::2][:7] if isinstance(est, ReferenceGenerator) else log.volts[1::2][:7]
        np.testing.assert_allclose(back.predict(X), est.predict(X), rtol=0, atol=1e-9)
        assert back.provenance_["source"]["env"] == "PaulSegment-v0"
        assert back.provenance_["random_state"] == 0 and back.provenance_["n_samples"] == 250
        assert back.get_params() == est.get_params()


def test_deterministic_under_seed(log):
    a = StateEstimator(random_state=3, max_epochs=30).fit(log)
    b = StateEstimator(random_state=3, max_epochs=30).fit(log)
    c = StateEstimator(random_state=4, max_epochs=30).fit(log)
    wa, wb, wc = module_weights(a), module_weights(b), module_weights(c)
    assert all(np.array_equal(wa[k], wb[k]) for k in wa)
    assert not all(np.array_equal(wa[k], wc[k]) for k in wa if wa[k].shape == wc[k].shape)


def test_bad_input_raises(nets, log):
    ref, _ = nets
    with pytest.raises(ValueError):
        ref.predict(np.zeros((4, 2)))
    with pytest.raises(ValueError):
        ref.predict(np.full((2, 3), np.nan))
    with pytest.raises(ValueError):
        ReferenceGenerator(activation="softmax").fit(log)
    with pytest.raises(ValueError):
        ReferenceGenerator().fit(np.zeros((20, 3)), np.zeros((19, 3)))
    with pytest.raises(ValueError):  # a log without the deflate-inflate protocol
        short = synth(5, seed=1)
        ReferenceGenerator().fit(short)
    with pytest.raises(NotFittedError):
        StateEstimator().predict(np.zeros(3))
    with pytest.raises(ValueError):
        PaulController(ReferenceGenerator())


def test_estimator_tracks_inflation_times(nets, log):
    _, est = nets
    idx = inflation_rows(log)
    spread = np.std(log.u[idx], axis=0)
    assert np.all(est.test_rmse_ < 0.15 * spread), (est.test_rmse_, spread)


def test_reference_generator_beats_constant_guess(nets, targets):
    ref, est = nets
    env = PaulSegmentEnv(effects=EFFECTS)
    ctl = PaulController(ref, est)
    ctl.reset(env, seed=0)
    err = np.array([ctl.reach(env, x, deflate=True, closed_loop=False).error_mm
                    for x in targets])
    const = np.linalg.norm(targets - targets.mean(0), axis=1)
    assert err.mean() < 0.25 * const.mean(), (err.mean(), const.mean())


def test_closed_loop_beats_open_loop_without_deflation(nets, targets):
    ref, est = nets
    env = PaulSegmentEnv(effects=EFFECTS)
    means = {}
    for closed in (False, True):
        ctl = PaulController(ref, est)
        ctl.reset(env, seed=0)
        res = [ctl.reach(env, x, deflate=False, closed_loop=closed) for x in targets]
        means[closed] = np.mean([r.error_mm for r in res])
        if closed:
            assert max(len(r.commands_ms) for r in res) <= ctl.n_iter
            assert all(np.all(np.abs(c) <= 300.0) for r in res for c in r.commands_ms)
    assert means[True] < 0.5 * means[False], means


def test_reach_requires_reset(nets):
    ref, est = nets
    with pytest.raises(ValueError):
        PaulController(ref, est).reach(PaulSegmentEnv(), np.zeros(3), True, True)
