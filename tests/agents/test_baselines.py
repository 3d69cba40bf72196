"""GP and FNN learn known functions; the geometric model inverts its own map and the robot's."""

import numpy as np
import pytest
from scipy.optimize import approx_fprime

from softenvs.agents.seed000.bench import execute, make_env, make_sim
from softenvs.agents.seed000 import FNN, GaussianProcess, GeometricIK
from softenvs.agents.seed000.baselines import allocate_moment, chamber_directions, gp_nll
from softenvs.replay import synth
from fixtures_seed000 import rng  # noqa: F401  (pytest fixtures)


def _known(rng, n):
    X = rng.uniform(-2, 2, (n, 2))
    Y = np.c_[np.sin(1.5 * X[:, 0]) + 0.5 * X[:, 1] ** 2, X[:, 0] * X[:, 1]]
    return X, Y


@pytest.mark.parametrize("ard", [True, False])
def test_gp_marginal_likelihood_gradient(ard, rng):
    X = rng.normal(size=(30, 3))
    y = np.sin(X[:, 0]) + 0.1 * rng.normal(size=30)
    p = rng.normal(size=(3 if ard else 1) + 2) * 0.3
    _, g = gp_nll(p, X, y, ard)
    num = approx_fprime(p, lambda q: gp_nll(q, X, y, ard)[0], 1e-6)
    np.testing.assert_allclose(g, num, rtol=1e-4, atol=1e-4)


def test_gp_learns_a_known_function(rng):
    X, Y = _known(rng, 200)
    Xt, Yt = _known(rng, 200)
    gp = GaussianProcess(val_fraction=0.0, n_restarts=1).fit(X, Y)
    err = np.sqrt(np.mean((gp.predict(Xt) - Yt) ** 2))
    assert err < 0.03 * Yt.std()
    # the fitted noise is small: the data are noise-free
    assert np.all(np.exp(gp.log_params_[:, -1]) < 0.05)


def test_fnn_learns_a_known_function(rng):
    X, Y = _known(rng, 400)
    Xt, Yt = _known(rng, 200)
    fnn = FNN(hidden=(32, 32), lr=1e-2, epochs=300, val_fraction=0.1, verbose=False).fit(X, Y)
    err = np.sqrt(np.mean((fnn.predict(Xt) - Yt) ** 2))
    assert err < 0.1 * Yt.std()
    assert fnn.history_["val"][fnn.history_["best_epoch"]] < 0.1 * fnn.history_["val"][0]


def test_allocate_moment_is_exact_and_non_negative(rng):
    D = chamber_directions()
    M = rng.normal(size=(50, 2))
    p = allocate_moment(M, D)
    assert np.all(p >= 0) and np.all((p > 1e-12).sum(axis=1) <= 2)
    np.testing.assert_allclose(p @ D, M, atol=1e-12)


def test_geometric_ik_inverts_the_hysteresis_free_robot():
    sim = make_sim(1, None)
    log = synth(sim, "SoftPneumatic1Seg-v0", 150, seed=0)
    geo = GeometricIK().fit(log)
    q = np.array([[1.2, 0.0, 0.0], [0.0, 0.6, 1.1], [0.4, 0.0, 0.9]])
    np.testing.assert_allclose(geo.inverse(geo.forward(q)), q, atol=1e-8)
    # the chambers push the tip away from themselves: bending plane opposite to M
    assert abs(abs(geo.alpha_) - np.pi) < 0.1
    targets = geo.forward(np.array([[1.0, 0.5, 0.0], [0.0, 0.3, 1.4], [1.5, 0.0, 1.5]]))
    rest = geo.rest_["distal_tip"][:2]
    P = execute(make_env("SoftPneumatic1Seg-v0", None), geo.predict_path(targets))
    assert np.sqrt(np.mean(np.sum((P[:, 0, :2] - rest - targets) ** 2, axis=1))) < 0.25  # mm
