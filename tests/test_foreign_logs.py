"""The diagnosis on logs from a different simulator (tests/foreign_sim.py: PCC kinematics,
Bouc-Wen, leakage drift, ... in the raw korn2026 EM format), never made by softenvs."""

import pytest

import foreign_sim  # noqa: E402  (tests/ is on sys.path: rootdir conftest)
from softenvs.diagnose import diagnose
from softenvs.logs import load_log
from softenvs.robots.pneumatic.spec import RobotSpec

ENV = "SoftPneumatic2Seg-v0"
# every effect of shared/EFFECTS.md that the flagship supports
VERIFIED = ["hysteresis", "creep", "crosstalk", "delay", "drift", "stiffening", "asymmetry",
            "quantization", "payload"]


@pytest.mark.slow
@pytest.mark.parametrize("effect", VERIFIED)
def test_foreign_hidden_effect_ranks_first(tmp_path, effect):
    log = load_log(foreign_sim.make_log(tmp_path / "raw.csv", [effect], 150, 2))
    assert log.meta["source_format"] == "korn-raw"
    doc, _ = diagnose(log, ENV, RobotSpec())
    top = doc["ranking"][0]
    assert top["effect"] == effect, doc["ranking"][:3]
    assert (top["improvement"] >= 0.5
            or top["heldout_rmse_mm"] <= 1.5 * doc["noise_floor_mm"]), top
    # the verdict names it first; 'partial' where the residual left is structured (measured
    # with step 7: Bouc-Wen hysteresis, not our play operators, 2.0 x floor; stiffening 1.51 x,
    # just over the 1.5 x line; the other seven 'effect', 0.64-1.37 x)
    v = doc["verdict"]
    print(f"measured: foreign {effect} -> {v['kind']} {v['effects']}, "
          f"{v['remaining_over_floor']:.2f} x floor")
    assert v["kind"] in ("effect", "partial") and v["effects"][0] == effect, v["text"]


def test_foreign_nominal_log_is_explained_by_the_nominal_model(tmp_path):
    """Geometry, stiffness and mounting differ from softenvs' defaults; the fitted nominal model
    must still reach the noise floor, or every diagnosis would chase a geometry error."""
    from softenvs.fit import fit_model

    log = load_log(foreign_sim.make_log(tmp_path / "raw.csv", [], 100, 3))
    fit = fit_model(log, ENV, RobotSpec())
    from softenvs.diagnose import noise_floor_mm

    assert fit.heldout_rmse_mm < 1.5 * noise_floor_mm(log)
