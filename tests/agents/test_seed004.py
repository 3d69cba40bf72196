"""Seed 004 (FiberSPA-v0): sixth-order characterisation fits and the adaptive PID."""

import numpy as np
import pytest

from softenvs.agents.common.base import NotFittedError
from softenvs.agents.seed004 import (AdaptivePID, CharacterisationFit, single_chamber_samples,
                            square_trajectory, track, wrap_deg)
from softenvs.agents.seed004.bench import EFFECTS
from softenvs.robots.fiber_spa.env import FiberSPAEnv
from softenvs.robots.fiber_spa.synth import synth


@pytest.fixture(scope="module")
def log():
    return synth(600, seed=0, effects=EFFECTS)


@pytest.fixture(scope="module")
def fit(log):
    return CharacterisationFit().fit(log)


def test_fit_reproduces_characterisation(fit, log):
    assert fit.coef_.shape == (3, 7)
    for i, (q, u) in enumerate(single_chamber_samples(log)):
        pred = fit.predict(np.stack([q] * 3, -1))[:, i]
        # within the chamber hysteresis: a few % of the 0.35 bar range (the seed: 1.9-3.1 %)
        assert np.std(u - pred) < 0.02 and np.max(np.abs(u - pred)) < 0.06
        assert np.isclose(np.std(u - pred), fit.residual_std_[i])
    q = np.array([[10.0, 20.0, 30.0], [40.0, 35.0, 25.0]])
    np.testing.assert_allclose(fit.angles(fit.predict(q)), q, atol=0.05)


def test_fit_recovers_known_polynomial():
    rng = np.random.default_rng(0)
    Q = rng.uniform(0, 90, (200, 3))
    coef = np.array([[1e-11, -2e-9, 1e-7, 2e-6, 1e-4, 4e-3, 0.05]] * 3) * [[1], [1.2], [0.8]]
    U = np.stack([np.polyval(coef[i], Q[:, i]) for i in range(3)], -1)
    f = CharacterisationFit(intercept=True).fit(Q, U)
    np.testing.assert_allclose(f.predict(Q), U, atol=1e-9)
    assert np.all(f.residual_std_ < 1e-9)
    g = CharacterisationFit(intercept=False, offset_bar=0.05).fit(Q, U)
    assert np.all(g.coef_[:, -1] == 0.0)
    np.testing.assert_allclose(g.predict(np.zeros(3)), 0.05)


def test_stiffness_is_the_derivative(fit):
    q = np.array([[20.0, 30.0, 40.0]])
    h = 1e-4
    num = (fit.predict(q + h) - fit.predict(q - h)) / (2 * h)
    np.testing.assert_allclose(fit.stiffness(q), num, rtol=1e-5)
    qp = fit.extreme_stiffness_angles()
    assert np.all(qp[:, 0] < qp[:, 1])  # softest before stiffest, as the seed's 20 / 92 deg


def test_save_load_and_bad_input(tmp_path, fit, log):
    back = CharacterisationFit.load(fit.save(tmp_path / "fit.pt"))
    np.testing.assert_array_equal(back.coef_, fit.coef_)
    assert back.provenance_["source"]["env"] == "FiberSPA-v0"
    again = CharacterisationFit().fit(log)
    np.testing.assert_array_equal(again.coef_, fit.coef_)
    with pytest.raises(ValueError):
        fit.predict(np.zeros((4, 2)))
    with pytest.raises(ValueError):
        fit.predict(np.array([np.nan, 0, 0]))
    with pytest.raises(ValueError):
        CharacterisationFit(degree=0).fit(log)
    with pytest.raises(ValueError):
        CharacterisationFit().fit(np.zeros((5, 3)), np.zeros((5, 3)))
    with pytest.raises(NotFittedError):
        CharacterisationFit().predict(np.zeros(3))
    with pytest.raises(ValueError):
        AdaptivePID(fit, lam_p=-1.0)
    with pytest.raises(ValueError):
        AdaptivePID(fit).command(np.array([np.nan, 0.0]), np.zeros(2))


def test_eq20_scheduling(fit):
    c = AdaptivePID(fit)
    qmin, qmax = c.q_points[:, 0], c.q_points[:, 1]
    np.testing.assert_allclose(c.gains(qmin), c.K_points[..., 0], rtol=1e-9)
    np.testing.assert_allclose(c.gains(qmax), c.K_points[..., 1], rtol=1e-9)
    assert np.all(c.K_points[1, :, 1] > c.K_points[1, :, 0])  # higher gain when bent
    # near straight Table 2's k is largest, yet eq. (20) interpolates between its two points:
    # the straight module gets the low gain (seed: "lower in the straight configuration")
    near = np.full(3, 2.0)
    assert np.all(fit.stiffness(near) > c.k_points[:, 1])
    np.testing.assert_allclose(c.gains(near), c.K_points[..., 0], rtol=1e-9)
    printed = AdaptivePID(fit, eq20_as_printed=True)
    np.testing.assert_allclose(printed.gains(qmax), c.K_points[..., 0], rtol=1e-9)
    fixed = AdaptivePID(fit, adaptive=False)
    np.testing.assert_allclose(fixed.gains(qmax), c.K_points[..., 0])


def test_square_trajectory():
    ref = square_trajectory(400, 35.0, laps=2)
    assert np.isclose(ref[:, 0].max(), 35.0) and np.isclose(ref[0, 0], 35.0)
    assert np.isclose(ref[:, 0].min(), 35.0 / np.sqrt(2), atol=0.05)
    np.testing.assert_allclose(ref[:200], ref[200:])
    assert np.all(np.abs(wrap_deg(np.diff(ref[:, 1]))) < 5.0)


def test_pid_converges_on_step(fit):
    env = FiberSPAEnv(step_mode="dynamic", effects=EFFECTS, control_period=0.05)
    ref = np.tile([30.0, 60.0], (80, 1))  # 4 s at 20 Hz
    ff = track(env, AdaptivePID(fit, feedback=False), ref)
    pid = track(env, AdaptivePID(fit), ref)
    last = slice(-20, None)
    err_pid = np.abs(pid["meas"][last] - ref[last]).mean(0)
    err_ff = np.abs(ff["meas"][last] - ref[last]).mean(0)
    assert err_pid[0] < 1.0 and err_pid[1] < 3.0, err_pid
    assert err_pid[0] < 0.5 * err_ff[0], (err_pid, err_ff)
    assert np.all(pid["u"] >= 0.0) and np.all(pid["u"] <= 0.4)


def test_feedforward_tracks_square(fit):
    """Table 2's convention (a_0 = 0 above the preload) keeps the S-shaped curve's steep start:
    one lap of the 35 deg square with the feedforward alone stays within 7.5 / 13.5 deg (theta /
    phi MAE; measured 5.4 / 11.2, against 11.2 / 16.3 with a fitted a_0)."""
    env = FiberSPAEnv(step_mode="dynamic", effects=EFFECTS, control_period=0.05)
    res = track(env, AdaptivePID(fit, feedback=False), square_trajectory(600, 35.0, 1),
                settle_steps=60)
    assert res["theta_mae"] < 7.5 and res["phi_mae"] < 13.5, (res["theta_mae"], res["phi_mae"])
