"""The calibrated simulator on the real korn2026 logs (read from ../shared; skipped if absent).

Reference: a Gaussian process from (current command, previous command, samples since the change)
to each tip, on the default split (last 20 % of the commands held out), leaves about 3.0 mm
(distal) / 1.4 mm (proximal) on the P log and 1.1 / 0.5 mm on the D log (issue 3).
"""

from pathlib import Path

import pytest

from softenvs.fit import fit_model
from softenvs.logs import load_log
from softenvs.robots.pneumatic.spec import RobotSpec

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "korn2026"
GP = {"P": {"distal_tip": 3.0, "proximal_tip": 1.4}, "D": {"distal_tip": 1.1, "proximal_tip": 0.5}}
# the effects diagnose ranks on these logs (creep, delay first; see README), plus the seed's two
EFFECTS = {"creep": {}, "delay": {}, "hysteresis": {}, "crosstalk": {}}


def _log(tag):
    files = sorted(DATA.glob(f"*{tag}.csv")) if DATA.is_dir() else []
    if not files:
        pytest.skip("shared/data/korn2026 not present")
    return load_log(files[0])


@pytest.mark.slow
@pytest.mark.parametrize("tag", ["D", "P"])
def test_calibrated_simulator_beats_the_black_box(tag):
    fit = fit_model(_log(tag), "SoftPneumatic2Seg-v0", RobotSpec(), EFFECTS)
    per = fit.per_sensor_heldout_rmse_mm
    for tip, ref in GP[tag].items():
        assert per[tip] < ref, (tip, per)
    if tag == "D":
        assert per["distal_tip"] <= 0.8
