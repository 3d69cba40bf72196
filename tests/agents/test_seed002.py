"""Seed 002 learners: estimator API, learned behaviour on the simulated rig, bench schema."""

import json

import numpy as np
import pytest
import torch

from softenvs.agents.common.base import module_weights
from softenvs.agents.seed002 import (EFFECTS, LearnedKinematics, collect, guided_coverage,
                            paper_accuracy, track, trajectory)
from softenvs.agents.seed002.rig import rmse_mm
from softenvs.robots.scissor_dtpm import kinematics as K
from softenvs.robots.scissor_dtpm.synth import synth

torch.set_num_threads(1)


def _analytic_arrays(n=80, seed=0):
    """Inverse-kinematics arrays from eq. (1)-(3) with a load-proportional sag (fast, no sim)."""
    rng = np.random.default_rng(seed)
    th = rng.uniform(5, 65, (n, 2))
    load = rng.choice([0.0, 100.0, 300.0], n)
    xy = K.forward_kinematics(*np.deg2rad(th).T, point="center") * 1e3
    xy[:, 1] -= 0.1 * load * np.cos(np.deg2rad(th[:, 0]))
    return np.column_stack([xy, load]), th


@pytest.fixture(scope="module")
def rig_data():
    train = synth(60, 3, effects=EFFECTS, sampling="uniform")        # 10 per load, 0-300 g
    rng = np.random.default_rng(11)
    test = collect(rng.integers(1100, 1701, (30, 2)).astype(float), 300.0, seed=12)
    return train, test


def test_fit_predict_save_load_roundtrip(tmp_path):
    X, y = _analytic_arrays()
    est = LearnedKinematics(arch="gru", epochs=30, random_state=1).fit(X, y)
    p = est.predict(X[:5])
    assert p.shape == (5, 2) and np.all(np.isfinite(p))
    path = est.save(tmp_path / "gru.pt")
    est2 = LearnedKinematics.load(path)
    np.testing.assert_allclose(est2.predict(X[:5]), p, rtol=1e-6, atol=1e-6)
    assert est2.get_params() == est.get_params()
    prov = est2.provenance_
    assert prov["random_state"] == 1 and prov["n_samples"] == len(X) and "date" in prov
    pwm = est2.predict_pwm(X[:5, :2], X[:5, 2])
    np.testing.assert_allclose(pwm, 1750 - 10 * p, rtol=1e-6)


@pytest.mark.parametrize("arch", ["gru", "lstm", "mlp"])
def test_deterministic_under_a_seed(arch):
    X, y = _analytic_arrays(40)
    a = LearnedKinematics(arch=arch, epochs=5, random_state=4).fit(X, y)
    b = LearnedKinematics(arch=arch, epochs=5, random_state=4).fit(X, y)
    c = LearnedKinematics(arch=arch, epochs=5, random_state=5).fit(X, y)
    wa, wb, wc = module_weights(a), module_weights(b), module_weights(c)
    for k in wa:
        np.testing.assert_array_equal(wa[k], wb[k])
    assert any(not np.array_equal(wa[k], wc[k]) for k in wa if k.startswith("net_"))


def test_bad_inputs_raise():
    X, y = _analytic_arrays(20)
    with pytest.raises(ValueError):
        LearnedKinematics(arch="transformer").fit(X, y)
    with pytest.raises(ValueError):
        LearnedKinematics(direction="sideways").fit(X, y)
    with pytest.raises(ValueError):
        LearnedKinematics(epochs=2).fit(X[:, :2], y)        # load feature missing
    with pytest.raises(ValueError):
        LearnedKinematics(epochs=2).fit(X, y[:, :1])
    bad = X.copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError):
        LearnedKinematics(epochs=2).fit(bad, y)
    with pytest.raises(ValueError):
        LearnedKinematics(epochs=2).fit(X)
    est = LearnedKinematics(epochs=2).fit(X, y)
    with pytest.raises(ValueError):
        est.predict(np.zeros((3, 4)))
    with pytest.raises(ValueError):
        est.predict_pwm(X[:3, :2])                          # load needed
    with pytest.raises(ValueError):
        trajectory("T3")
    with pytest.raises(ValueError):
        collect([[1400, np.inf]], 0.0)


def test_learned_models_beat_the_mean_and_the_load_feature_helps(rig_data):
    train, (th_te, xy_te, m_te) = rig_data
    # inverse GRU: held-out 300 g test points, angles (deg)
    inv = LearnedKinematics(arch="gru", epochs=300, random_state=0).fit(train)
    pred = inv.predict(np.column_stack([xy_te, m_te]))
    X, y = inv.arrays_from_log(train)
    rmse = np.sqrt(np.mean((pred - th_te) ** 2))
    rmse_mean = np.sqrt(np.mean((y.mean(0) - th_te) ** 2))
    assert rmse < 0.25 * rmse_mean
    assert paper_accuracy(th_te, pred)[0] > 98.0
    # forward GRU with and without the load feature, under 300 g: the load explains the sag
    fw = LearnedKinematics(arch="gru", direction="forward", epochs=300, random_state=0).fit(train)
    fw0 = LearnedKinematics(arch="gru", direction="forward", use_load=False, epochs=300,
                            random_state=0).fit(train)
    e_load = rmse_mm(fw.predict(np.column_stack([th_te, m_te])), xy_te)
    e_none = rmse_mm(fw0.predict(th_te), xy_te)
    _, Yt = fw.arrays_from_log(train)
    e_mean = rmse_mm(np.broadcast_to(Yt.mean(0), xy_te.shape), xy_te)
    assert e_load < 0.2 * e_mean
    assert e_load < 0.8 * e_none, (e_load, e_none)


def test_learned_ik_tracks_better_than_the_analytic_model(rig_data):
    train, _ = rig_data
    from softenvs.agents.seed002.rig import analytic_pwm

    ik = LearnedKinematics(arch="gru", epochs=300, random_state=0).fit(train)
    tg = trajectory("T1", 15)
    e_learned = rmse_mm(track(ik.predict_pwm(tg, 300.0), 300.0), tg)
    e_analytic = rmse_mm(track(analytic_pwm(tg), 300.0), tg)
    assert e_learned < 0.7 * e_analytic, (e_learned, e_analytic)


def test_guided_sampling_covers_low_manipulability_better():
    cov_g, cov_u, w_g, w_u = [], [], [], []
    for s in range(3):
        g = synth(25, s, sampling="manipulability").u
        u = synth(25, s, sampling="uniform").u
        cov_g.append(guided_coverage(g))
        cov_u.append(guided_coverage(u))
        w_g.append(np.median(K.paper_manipulability(*K.pwm_to_angle(g).T)))
        w_u.append(np.median(K.paper_manipulability(*K.pwm_to_angle(u).T)))
    assert np.mean(cov_g) < 0.9 * np.mean(cov_u)
    assert np.mean(w_g) < np.mean(w_u)


def test_quick_bench_json_schema(tmp_path, monkeypatch):
    from softenvs.agents import bench
    from softenvs.agents.seed002 import bench as b2

    tiny = b2.Config002(epochs=5, n_seeds=1, reps=2, n_points=3, wrong_actual=(0,),
                        wrong_inputs=(0, 300), dist_seeds=1, n_per_load=3, n_test=6,
                        n_test0=6, dist_cases=(("manipulability", 6), ("uniform", 6)))
    monkeypatch.setattr(b2.Config002, "quick", classmethod(lambda cls, seed=0: tiny))
    out = tmp_path / "s2.json"
    assert bench.main(["seed002", "--quick", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["benchmark"] == "seed002" and doc["rows"]
    for r in doc["rows"]:
        assert set(r) == {"method", "setting", "metric", "ours", "paper"}
        assert isinstance(r["ours"], float)
    methods = {r["method"] for r in doc["rows"]}
    assert {"GRU+Conv1D", "LSTM+Conv1D", "MLP 128-64-32-8", "Analytic eq. (4)"} <= methods
    papers = {(r["method"], r["setting"], r["metric"]): r["paper"] for r in doc["rows"]}
    assert papers[("Analytic eq. (4)", "T1 @ 250 g", "rmse_mm")] == 55.71
    assert papers[("GRU+Conv1D (learned)", "T2 @ 0 g", "rmse_mm")] == 11.46
    ours = {(r["method"], r["setting"], r["metric"]): r["ours"] for r in doc["rows"]}
    sag = ours[("simulator", "T1, same PWMs, 0 g vs 300 g", "platform shift mean_y_mm")]
    assert -40.0 < sag < -10.0                     # the wrong-load study's physical scale
    assert ("GRU+Conv1D, uniform training data", "T1 actual 0 g",
            "rmse ratio wrong(300 g)/correct") in ours



def test_track_registers_effects_and_applies_the_actual_load(monkeypatch):
    """A fresh ``softenvs.agents.seed002`` (no synth imported, no "dtpm" effects registered) can run the
    rig, and ``track`` puts the actual load on the platform: the same T1 PWMs sag by tens of
    mm (-Y) at 300 g (the error a load-aware model must make with a 300 g wrong input)."""
    import importlib
    import sys

    from softenvs.effects.base import KIND_REGISTRY

    monkeypatch.delitem(KIND_REGISTRY, "dtpm", raising=False)
    for name in list(sys.modules):
        if name.startswith(("softenvs.agents.seed002", "softenvs.robots.scissor_dtpm")):
            monkeypatch.delitem(sys.modules, name)
    fresh = importlib.import_module("softenvs.agents.seed002")
    U = fresh.analytic_pwm(trajectory("T1", 4))
    d = fresh.track(U, 300.0, seed=3, noise=False) - fresh.track(U, 0.0, seed=3, noise=False)
    dx, dy = d.mean(0)
    assert -40.0 < dy < -10.0, (dx, dy)   # compliance sag under 300 g
    assert abs(dx) < abs(dy)
