"""``python -m softenvs.agents.bench seed001 --quick --json F``: schema and the paper's numbers."""

import json
import math
import subprocess
import sys

KEYS = {"method", "setting", "metric", "ours", "paper"}


def test_seed001_quick_json(tmp_path):
    out = tmp_path / "s1.json"
    res = subprocess.run([sys.executable, "-m", "softenvs.agents.bench", "seed001", "--quick", "--json",
                          str(out)], capture_output=True, text=True, timeout=180)
    assert res.returncode == 0, res.stderr[-2000:]
    doc = json.loads(out.read_text())
    assert doc["benchmark"] == "seed001" and doc["config"]["quick"] is True
    for row in doc["rows"]:
        assert set(row) == KEYS
        assert isinstance(row["ours"], float) and math.isfinite(row["ours"])
        assert row["paper"] is None or isinstance(row["paper"], float)
    rows = {(r["method"], r["setting"], r["metric"]): r for r in doc["rows"]}
    assert rows[("closed loop", "with deflation", "mean_error_mm")]["paper"] == 3.94
    assert rows[("closed loop", "without deflation", "mean_error_mm")]["paper"] == 4.59
    assert rows[("closed loop", "all 40", "mean_error_mm")]["paper"] == 4.27
    assert rows[("open loop", "all 40", "mean_error_mm")]["paper"] is None
    assert "| method | setting | metric | ours |" in res.stdout
