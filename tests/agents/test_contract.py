"""The estimator contract every seed-000 agent follows (sklearn style, reproducible, saveable)."""

import numpy as np
import pytest
import torch

from softenvs.agents.common import BaseEstimator, NotFittedError, clone, load, module_weights
from softenvs.agents.seed000 import (FNN, RSCC, CCGeometric, CrosstalkPredictor, GaussianProcess,
                            GeometricIK, MonolithicLSTM, SequenceIK)
from fixtures_seed000 import log1, logs2, rng  # noqa: F401  (pytest fixtures)

FAST = dict(epochs=3, verbose=False)
PATH1 = np.array([[0.5, 0.2], [1.5, -0.5], [-1.0, 1.0], [0.0, -2.0], [2.0, 2.0]])
PATH2 = np.array([[2.0, 1.0], [-3.0, 4.0], [5.0, -2.0], [0.5, 0.5]])
Q1 = np.array([[0.0, 1.2, 0.0], [1.0, 0.0, 0.5], [0.3, 0.3, 0.0], [0.0, 0.0, 1.6]])


def single(est):
    return est, "log1", lambda e: e.predict_path(PATH1)


CASES = {
    "lstm": lambda: single(SequenceIK(arch="lstm", input="U", m=2, **FAST)),
    "transformer": lambda: single(SequenceIK(arch="transformer", input="U", m=1, d_model=32,
                                             dim_feedforward=64, **FAST)),
    "lstm_X": lambda: single(SequenceIK(arch="lstm", input="X", m=0, **FAST)),
    "gp": lambda: single(GaussianProcess(n_restarts=1, max_iter=30)),
    "fnn": lambda: single(FNN(**FAST)),
    "geometric": lambda: single(GeometricIK()),
    "monolithic": lambda: (MonolithicLSTM(m=1, **FAST), "logs2",
                           lambda e: e.predict_path(np.c_[PATH1[:4] / 2, PATH2 / 3])),
    "crosstalk": lambda: (CrosstalkPredictor("p2d", m=2, **FAST), "prox",
                          lambda e: e.predict_path(Q1)),
    "rscc": lambda: (RSCC(m=1, **FAST), "logs2", lambda e: e.predict_path(PATH2)),
    "ccgeometric": lambda: (CCGeometric(), "logs2", lambda e: e.predict_path(PATH2)),
}
STOCHASTIC = ["lstm", "transformer", "fnn", "monolithic", "crosstalk", "rscc"]


@pytest.fixture
def data(log1, logs2):
    return {"log1": log1, "logs2": list(logs2), "prox": logs2[0]}


def _fit(name, data, **params):
    est, key, pred = CASES[name]()
    est.set_params(**params)
    return est, est.fit(data[key]), pred


@pytest.mark.parametrize("name", sorted(CASES))
def test_init_stores_params_only_and_clone_round_trips(name):
    est, _, _ = CASES[name]()
    assert set(vars(est)) == set(est.get_params())  # __init__ stores its arguments, nothing else
    assert not any(k.endswith("_") for k in vars(est))
    c = clone(est)
    assert type(c) is type(est) and c is not est
    assert c.get_params() == est.get_params()
    c.set_params(random_state=123)
    assert c.get_params()["random_state"] == 123 and est.get_params()["random_state"] != 123
    with pytest.raises(ValueError):
        est.set_params(no_such_parameter=1)


@pytest.mark.parametrize("name", sorted(CASES))
def test_fit_returns_self_and_save_load_predicts_identically(name, data, tmp_path):
    est, fitted, pred = _fit(name, data)
    assert fitted is est
    learned = [k for k in vars(est) if k.endswith("_")]
    assert learned and "provenance_" in learned
    prov = est.provenance_
    for key in ("source", "random_state", "softenvs_version", "date"):
        assert key in prov
    assert prov["softenvs_version"] == "0.1.0"
    y = pred(est)
    assert np.all(np.isfinite(y))
    path = est.save(tmp_path / f"{name}.pt")
    back = load(path)
    assert type(back) is type(est)
    assert back.get_params() == est.get_params()
    np.testing.assert_array_equal(pred(back), y)
    assert type(est).load(path).get_params() == est.get_params()
    # a clone is unfitted and refuses to predict
    with pytest.raises(NotFittedError):
        pred(clone(est))


def test_load_refuses_another_class(data, tmp_path):
    est, _, _ = _fit("geometric", data)
    path = est.save(tmp_path / "g.pt")
    with pytest.raises(TypeError):
        SequenceIK.load(path)
    assert isinstance(BaseEstimator.load(path), GeometricIK)


def test_saved_file_records_log_source(data, tmp_path):
    est, _, _ = _fit("lstm", data)
    payload = torch.load(est.save(tmp_path / "a.pt"), weights_only=True)
    assert payload["class"] == "seed000.SequenceIK"  # a registry name, not an import path
    back = load(tmp_path / "a.pt")
    assert back.provenance_["source"]["sources"] == ["softenvs synth seed=0"]
    assert back.provenance_["random_state"] == 0


@pytest.mark.parametrize("name", STOCHASTIC)
def test_random_state_determines_the_weights(name, data):
    a = module_weights(_fit(name, data, random_state=7)[0])
    b = module_weights(_fit(name, data, random_state=7)[0])
    c = module_weights(_fit(name, data, random_state=8)[0])
    assert a.keys() == b.keys() == c.keys() and len(a) > 0
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert any(not np.array_equal(a[k], c[k]) for k in a)


def test_gp_fit_is_deterministic(data):
    a = _fit("gp", data, random_state=1, n_restarts=0)[0]
    b = _fit("gp", data, random_state=1, n_restarts=0)[0]
    np.testing.assert_array_equal(a.alpha_, b.alpha_)
    np.testing.assert_array_equal(a.log_params_, b.log_params_)


def test_fit_on_arrays_and_bad_windows(rng):
    W = rng.normal(size=(60, 3, 8))
    y = rng.normal(size=(60, 3))
    est = SequenceIK(m=2, **FAST).fit(W, y)
    assert est.predict(W).shape == (60, 3)
    assert est.n_train_ + est.n_val_ == 60 and est.n_val_ > 0
    with pytest.raises(ValueError):
        est.predict(rng.normal(size=(5, 2, 8)))  # wrong window length
    with pytest.raises(ValueError):
        SequenceIK(m=1, **FAST).fit(W, y)  # m=1 needs windows of 2 steps
    with pytest.raises(ValueError):
        SequenceIK(arch="gru", **FAST).fit(W, y)
    with pytest.raises(ValueError):
        est.to_rel(np.zeros(3))  # fitted on arrays: no rest pose
