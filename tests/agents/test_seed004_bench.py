"""``python -m softenvs.agents.bench seed004 --quick --json F``: schema and the paper's numbers."""

import json
import math
import subprocess
import sys

KEYS = {"method", "setting", "metric", "ours", "paper"}


def test_seed004_quick_json(tmp_path):
    out = tmp_path / "s4.json"
    res = subprocess.run([sys.executable, "-m", "softenvs.agents.bench", "seed004", "--quick", "--json",
                          str(out)], capture_output=True, text=True, timeout=180)
    assert res.returncode == 0, res.stderr[-2000:]
    doc = json.loads(out.read_text())
    assert doc["benchmark"] == "seed004" and doc["config"]["quick"] is True
    for row in doc["rows"]:
        assert set(row) == KEYS
        assert isinstance(row["ours"], float) and math.isfinite(row["ours"])
        assert row["paper"] is None or isinstance(row["paper"], float)
    rows = {(r["method"], r["metric"]): r for r in doc["rows"] if r["method"] != "sixth-order fit"}
    assert rows[("feedforward + adaptive PID", "theta_mae_deg")]["paper"] == 0.75
    assert rows[("feedforward + adaptive PID", "phi_mae_deg")]["paper"] == 1.8
    assert rows[("feedforward only", "theta_mae_deg")]["paper"] is None
    fits = [r for r in doc["rows"] if r["method"] == "sixth-order fit"]
    assert [r["paper"] for r in fits] == [6.67e-3, 1.08e-2, 7.19e-3]
