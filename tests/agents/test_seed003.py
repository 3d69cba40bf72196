"""Seed 003 learners: estimator API, learned behaviour on the simulated trunk, bench schema."""

import json

import numpy as np
import pytest
import torch

from softenvs.agents.common.base import module_weights
from softenvs.agents.seed003 import Arch1, Arch2, log_arrays, rmse_mm
from softenvs.agents.seed003.bench import robust_synth

torch.set_num_threads(1)


@pytest.fixture(scope="module")
def logs():
    train = robust_synth(40, 7, effects="all", motif="random", sample_period=1.0)
    val = robust_synth(6, 8, effects="all", motif="random", sample_period=1.0)
    return train, val


def _arrays(n=60, seed=0):
    rng = np.random.default_rng(seed)
    V = rng.normal(size=(n, 12))
    W = rng.normal(size=(12, 9))
    return V, np.tanh(V @ W / 3.0)


def test_log_arrays_follow_algorithm1(logs):
    train, _ = logs
    V, Q, dt = log_arrays(train)
    assert V.shape == (len(train.t), 12) and Q.shape == (len(train.t), 9)
    assert dt == pytest.approx(1.0)
    # q from the noisy logged poses agrees with the synthesiser's noise-free q to < 0.5 mm
    q_true = np.array(train.meta["configuration_m"]).reshape(len(train.t), 9) * 1e3
    assert np.sqrt(np.mean((Q - q_true) ** 2)) < 0.5
    assert Q.std(0).max() > 2.0  # the arm moves by millimetres


@pytest.mark.parametrize("cls", [Arch1, Arch2])
def test_fit_predict_save_load_roundtrip_and_determinism(cls, tmp_path):
    V, Q = _arrays()
    kw = dict(epochs=4, random_state=3)
    if cls is Arch2:
        kw["chunk"] = 10
    a = cls(**kw).fit([V], [Q])
    b = cls(**kw).fit([V], [Q])
    c = cls(**{**kw, "random_state": 4}).fit([V], [Q])
    wa, wb, wc = module_weights(a), module_weights(b), module_weights(c)
    for k in wa:
        np.testing.assert_array_equal(wa[k], wb[k])
    assert any(not np.array_equal(wa[k], wc[k]) for k in wa if k.startswith("net_"))
    p = a.predict(V)
    assert p.shape == (len(V), 9) and np.all(np.isfinite(p))
    path = a.save(tmp_path / "m.pt")
    a2 = cls.load(path)
    np.testing.assert_allclose(a2.predict(V), p, rtol=1e-6, atol=1e-6)
    assert a2.provenance_["random_state"] == 3 and a2.provenance_["n_samples"] == len(V)
    assert isinstance(a2.predict([V, V[:20]]), list)


def test_bad_inputs_raise():
    V, Q = _arrays(30)
    with pytest.raises(ValueError):
        Arch1(epochs=2).fit([V[:, :11]], [Q])
    with pytest.raises(ValueError):
        Arch1(epochs=2).fit([V], [Q[:, :8]])
    with pytest.raises(ValueError):
        Arch1(epochs=2).fit([V])
    bad = V.copy()
    bad[3, 2] = np.nan
    with pytest.raises(ValueError):
        Arch2(epochs=2, chunk=5).fit([bad], [Q])
    with pytest.raises(ValueError):
        Arch2(dropout=1.0).fit([V], [Q])
    with pytest.raises(ValueError):
        Arch2(chunk=100, epochs=2).fit([V], [Q])   # every sequence shorter than a chunk
    with pytest.raises(ValueError):
        Arch1(h1=0).fit([V], [Q])
    est = Arch1(epochs=2).fit([V], [Q])
    with pytest.raises(ValueError):
        est.predict(np.zeros((5, 3)))
    with pytest.raises(ValueError):
        log_arrays(np.zeros((3, 12)))


def test_trained_models_beat_the_mean_predictor(logs):
    train, val = logs
    _, Qv, _ = log_arrays(val)
    _, Qt, _ = log_arrays(train)
    base = rmse_mm(Qv, np.broadcast_to(Qt.mean(0), Qv.shape))
    a1 = Arch1(h1=32, h2=32, epochs=150, random_state=0).fit(train, val=val)
    a2 = Arch2(hidden=64, dropout=0.1, epochs=200, chunk=10, lr=1e-2,
               random_state=0).fit(train, val=val)
    e1, e2 = rmse_mm(Qv, a1.predict(val)), rmse_mm(Qv, a2.predict(val))
    assert e1 < 0.7 * base, (e1, base)
    assert e2 < 0.7 * base, (e2, base)


def test_quick_bench_json_schema(tmp_path, monkeypatch, logs):
    from softenvs.agents import bench
    from softenvs.agents.seed003 import bench as b3

    # the fixture's logs stand in for the synthesised ones (the simulator is the slow part)
    monkeypatch.setattr(b3, "datasets", lambda cfg: (logs[0], [logs[1]]))
    tiny = b3.Config003(n_train=15, n_val=3, epochs1=3, epochs2=2, grid1=((8, 8),),
                        grid2=((0.1, 10),))
    monkeypatch.setattr(b3.Config003, "quick", classmethod(lambda cls, seed=0: tiny))
    out = tmp_path / "s3.json"
    assert bench.main(["seed003", "--quick", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["benchmark"] == "seed003"
    rows = doc["rows"]
    assert [r["method"] for r in rows] == ["mean predictor", "Arch. 1 (MLP + LPF)",
                                           "Arch. 2 (LSTM + DL + FC)"]
    for r in rows:
        assert set(r) == {"method", "setting", "metric", "ours", "paper"}
        assert r["metric"] == "rmse_mm" and r["ours"] > 0
    assert len(b3.GRID1) == 16 and len(b3.GRID2) == 9
    full = b3.Config003()
    assert (0.1, 200) in full.grid2 and (32, 8) in full.grid1
