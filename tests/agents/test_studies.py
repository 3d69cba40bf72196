"""Seed-000 studies: ``softenvs.agents.bench sim2real`` (korn2026 real log; skipped if ../shared is
absent) and ``softenvs.agents.bench sample-efficiency`` (simulation): schema, no leakage between
calibration, fine-tune and test commands, determinism, and what the quick runs reliably show."""

import json
import math
import os
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from softenvs.agents.seed000 import sample_efficiency as se
from softenvs.agents.seed000 import sim2real as s2r

KEYS = {"method", "setting", "metric", "ours", "paper"}


def _bench_json(name, tmp_path):
    out = tmp_path / f"{name}.json"
    env = {**os.environ, "AGENTS_PLOT_DIR": str(tmp_path)}
    res = subprocess.run([sys.executable, "-m", "softenvs.agents.bench", name, "--quick", "--json",
                          str(out)], capture_output=True, text=True, timeout=300, env=env)
    assert res.returncode == 0, res.stderr[-2000:]
    doc = json.loads(out.read_text())
    assert doc["benchmark"] == name and doc["config"]["quick"] is True
    for row in doc["rows"]:
        assert set(row) == KEYS
        assert isinstance(row["ours"], float) and math.isfinite(row["ours"])
        assert row["paper"] is None or isinstance(row["paper"], float)
    png = tmp_path / f"{name.replace('-', '_')}_quick.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    return {(r["method"], r["setting"], r["metric"]): r["ours"] for r in doc["rows"]}, doc


def _need_data():
    if s2r.find_log() is None:
        pytest.skip("shared/data/korn2026 not present")


# ----------------------------------------------------------------------------- sim2real
def test_sim2real_splits_never_leak():
    _need_data()
    from softenvs.fit import split_mask
    from softenvs.logs import load_log

    cfg = s2r.Sim2RealConfig()
    log = load_log(s2r.find_log())
    W, Y, idx, is_test, st = s2r.real_windows(log, cfg)
    raw = s2r._settled_raw_index(log, st)
    assert np.all(np.diff(raw) > 0) and np.allclose(log.u[raw], st.u)
    # the calibration residual sees exactly the non-test commands' samples
    cal = split_mask(log, 1.0 - cfg.test_fraction)
    test_cmds = set(idx[is_test])
    assert not any(cal[raw[i]] for i in test_cmds)
    assert 80 <= len(test_cmds) <= 110
    for k in (25, 50, 100):
        blocks = s2r.blocks_for(idx, is_test, k, cfg.n_blocks, cfg.m)
        seen = set()
        for a, mask in blocks:
            used = set(idx[mask])
            assert used and not used & test_cmds and not used & seen
            # every input state of a block window (k-m-1..k) is one of the block's k commands
            assert min(used) - cfg.m - 1 >= a and max(used) < a + k
            assert all(cal[raw[i]] for i in used)
            seen |= used


def test_fine_tune_is_deterministic_and_keeps_the_pretrained_scaling():
    rng = np.random.default_rng(0)
    W = rng.normal(size=(60, 3, 8))
    Y = rng.uniform(0, 1.8, size=(60, 3))
    from softenvs.agents.seed000 import SequenceIK

    base = SequenceIK(m=2, epochs=2, verbose=False, random_state=0).fit(W, Y)
    groups = np.arange(60) // 10
    a = s2r.fine_tune(base, W[:30], Y[:30], groups[:30], 3, 1e-4, 0.2, seed=0)
    b = s2r.fine_tune(base, W[:30], Y[:30], groups[:30], 3, 1e-4, 0.2, seed=0)
    assert np.array_equal(a.predict(W), b.predict(W))
    assert np.array_equal(a.x_mean_, base.x_mean_) and np.array_equal(a.y_std_, base.y_std_)
    assert not np.allclose(a.predict(W), base.predict(W))  # the weights moved
    assert a.n_train_ + a.n_val_ == 30 and a.n_val_ > 0


def test_sim2real_tiny_run_is_deterministic():
    _need_data()
    cfg = replace(s2r.Sim2RealConfig.quick(), ks=(25,), n_blocks=1, n_sim=80, epochs_sim=3,
                  epochs_ft=3, epochs_real=3, calib_max_nfev=1)
    a, b = s2r.run(cfg), s2r.run(cfg)
    assert a["rows"] == b["rows"]


def test_sim2real_quick_bench(tmp_path):
    """Quick run (nominal calibration, 300 sim commands): fine-tuning the sim-pretrained net on
    100 real commands beats both the sim-only net and the same net trained on the 100 real
    commands from scratch, on the held-out real commands."""
    _need_data()
    rows, doc = _bench_json("sim2real", tmp_path)
    n_test = next(r["setting"] for r in doc["rows"] if r["method"] == "real-only")
    n_test = n_test.split(", ")[1]
    sim = next(v for (m, s, _), v in rows.items() if m == "sim-only")
    ft100 = rows[("fine-tuned", f"k=100 real commands, {n_test}", "rmse_bar")]
    ro100 = rows[("real-only", f"k=100 real commands, {n_test}", "rmse_bar")]
    assert ft100 < sim and ft100 < ro100, (ft100, sim, ro100)
    assert all(0.0 < v < 1.8 for (_, _, metric), v in rows.items() if metric == "rmse_bar")
    cal = rows[("calibrated simulator", "held-out real commands, proximal tip", "rmse_mm")]
    assert 0.2 < cal < 5.0


def test_sim2real_bench_without_data_exits_2(monkeypatch, capsys):
    from softenvs.agents.bench import Config

    monkeypatch.setattr(s2r, "find_log", lambda *a, **k: None)
    with pytest.raises(SystemExit) as exc:
        s2r.bench(Config.quick(), False)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "korn2026" in err[0]


# -------------------------------------------------------------------- sample efficiency
def test_sample_efficiency_tiny_run_is_deterministic():
    cfg = replace(se.SampleEffConfig.quick(), seg_sizes=(100,), mono_sizes=(400,), n_test=20,
                  steps=20)
    a, b = se.run(cfg), se.run(cfg)
    assert a["rows"] == b["rows"]
    c = a["curves"]
    assert c["segment 1"][100]["n_windows"] < 100 and c["monolithic"][400]["n_windows"] < 400


def test_sample_efficiency_quick_bench(tmp_path):
    """Quick run: five times the single-segment data lowers both segment models' held-out
    pressure error, and the paper's reduction rows carry its numbers."""
    rows, doc = _bench_json("sample-efficiency", tmp_path)
    for seg in ("segment 1", "segment 2"):
        small = rows[("RSCC segment LSTM", f"{seg}, n=100", "heldout_rmse_bar")]
        big = rows[("RSCC segment LSTM", f"{seg}, n=500", "heldout_rmse_bar")]
        assert big < small, (seg, small, big)
    paper = {(r["method"], r["setting"], r["metric"]): r["paper"] for r in doc["rows"]}
    assert paper[("RSCC segment LSTM", "n=100 -> 500 (mean of both segments)",
                  "val_mse_reduction_pct")] == 47.5
    assert paper[("Monolithic LSTM", "n=500 -> 2000", "val_mse_reduction_pct")] == 27.5
