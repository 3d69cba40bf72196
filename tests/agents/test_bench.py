"""The benchmark CLI: quick runs produce valid JSON with the paper's numbers beside ours."""

import json
import math
import subprocess
import sys

import pytest

KEYS = {"method", "setting", "metric", "ours", "paper"}


def _run(tmp_path, *args):
    out = tmp_path / "bench.json"
    res = subprocess.run([sys.executable, "-m", "softenvs.agents.bench", *args, "--quick", "--json",
                          str(out)], capture_output=True, text=True, timeout=180)
    assert res.returncode == 0, res.stderr[-2000:]
    doc = json.loads(out.read_text())
    assert set(doc) >= {"benchmark", "rows"}
    for row in doc["rows"]:
        assert set(row) == KEYS
        assert isinstance(row["ours"], float) and math.isfinite(row["ours"])
        assert row["paper"] is None or isinstance(row["paper"], float)
    assert "| method | setting | metric | ours |" in res.stdout
    return doc


def test_latency_quick_json(tmp_path):
    doc = _run(tmp_path, "latency")
    assert doc["benchmark"] == "latency"
    rows = {(r["method"], r["setting"]): r for r in doc["rows"]}
    rscc = rows[("RSCC (H=4)", "two segments, CC optimisation included")]
    assert rscc["paper"] == 28.0 and rscc["metric"] == "latency_ms" and rscc["ours"] > 0
    assert rows[("Monolithic LSTM", "two segments, CC optimisation included")]["paper"] == 48.0
    assert all(r["ours"] > 0 for r in doc["rows"])


def test_table3_quick_json(tmp_path):
    doc = _run(tmp_path, "table3")
    assert doc["benchmark"] == "table3" and doc["config"]["quick"] is True
    rows = doc["rows"]
    assert len(rows) == 26  # 13 models x (point-to-point, trajectory)
    methods = {r["method"] for r in rows}
    assert methods == {"LSTM", "Transformer", "GP", "FNN", "Geometric"}
    lstm2 = [r for r in rows if r["method"] == "LSTM" and r["setting"] == "Trajectory m=2 (U)"]
    assert lstm2[0]["paper"] == 0.80
    assert all(r["metric"] == "rmse_mm" and 0 < r["ours"] < 50 for r in rows)


@pytest.mark.parametrize("name", ["nope"])
def test_unknown_benchmark_is_an_error(name):
    res = subprocess.run([sys.executable, "-m", "softenvs.agents.bench", name], capture_output=True,
                         text=True, timeout=60)
    assert res.returncode != 0 and "invalid choice" in res.stderr
