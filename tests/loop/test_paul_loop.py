"""PaulSegment-v0 in the generic measurement loop (softenvs.loop): a hidden PAUL effect is
named first by diagnose and adding it cuts the weighted held-out error.

Logs: synth.synth (seed 001 protocol: full deflation, then unique inflation times), 60 protocol
points (120 rows), one hidden effect at its default parameters, diagnosed against the nominal
model. Scores are in units of the nominal sensor noise (camera 0.5 mm per axis, INA 5 mV).
"""

import json

import numpy as np
import pytest

from softenvs.loop import adapter_for, generic

ENV = "PaulSegment-v0"
N_COMMANDS = 60
A = adapter_for(ENV)
CANDIDATES = {"payload", "crosstalk", "sensor_nonlinearity"}


def _log(effects=None, seed=1, n=N_COMMANDS):
    return A.synth(n, seed, effects)


def test_adapter_contract():
    assert set(A.candidates()) == CANDIDATES
    log = _log(n=8)
    M = A.measured(log)
    assert M.shape == (16, 6)
    P = A.simulate({p.name: p.start for p in A.nominal}, [], log)
    assert P.shape == M.shape and np.all(np.isfinite(P))
    # noise-free nominal replay sits within a few sigma of the noisy nominal log
    assert np.sqrt(np.mean((P[:, :3] - M[:, :3]) ** 2)) < 3 * 0.5
    assert np.sqrt(np.mean((P[:, 3:] - M[:, 3:]) ** 2)) < 3 * 0.005
    b = A.blocks(log)
    assert b.tolist() == list(np.repeat(np.arange(8), 2))


def test_bad_input_raises_one_line_value_errors(tmp_path):
    with pytest.raises(ValueError, match="no measurement-loop adapter"):
        adapter_for("NoSuchRobot-v9")
    log = _log(n=10)
    with pytest.raises(ValueError, match="train_fraction"):
        generic.calibrate(log, A, {}, train_fraction=1.0)
    with pytest.raises(ValueError, match="unknown effect 'creep'"):
        generic.calibrate(log, A, {"creep": {}})
    with pytest.raises(ValueError, match="unknown nominal"):
        generic.calibrate(log, A, {}, start_nominal={"EI": 1.0})
    p = tmp_path / "bad.csv"
    log.save(p)
    lines = p.read_text().splitlines()
    lines[3] = lines[3].replace(lines[3].split(",")[5], "nan", 1)
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"row 4 column tip_y_mm: not finite") as e:
        A.load_log(p)
    assert "\n" not in str(e.value)
    with pytest.raises(ValueError, match="no such log file"):
        A.load_log(tmp_path / "missing.csv")


def test_save_load_roundtrip_replays_identically(tmp_path):
    log = _log(["crosstalk"], n=12)
    back = A.load_log(log.save(tmp_path / "paul.csv"))
    assert np.allclose(back.t, log.t, atol=1e-6) and np.array_equal(back.u, log.u)
    assert np.allclose(A.measured(back), A.measured(log), atol=1e-6)
    assert back.meta["hold_s"] == log.meta["hold_s"]
    nom = {p.name: p.start for p in A.nominal}
    assert np.allclose(A.simulate(nom, [], back), A.simulate(nom, [], log))


def test_nominal_fit_of_nominal_log_reaches_noise_floor():
    log = _log()
    r = generic.calibrate(log, A, {})
    floor = A.noise_floor(log)
    fs = generic.floor_score(floor, A.groups)
    # the floor estimate (deflation-row scatter) is close to the synthesised noise
    assert 0.8 * 0.5 < floor["tip_mm"] < 1.2 * 0.5
    assert 0.8 * 0.005 < floor["sensors_V"] < 1.2 * 0.005
    assert r.train_score <= 1.15 * fs, (r.train_score, fs)
    assert r.heldout_score <= 1.3 * fs, (r.heldout_score, fs)
    assert r.heldout_rmse_mm <= 1.3 * np.sqrt(3) * floor["tip_mm"]
    # the sensor calibration is recovered (mechanical scales trade against each other, see
    # the report: EI, EA and gain move together)
    assert abs(r.nominal["gauge_scale"] - 1) < 0.03 and abs(r.nominal["r_free_scale"] - 1) < 0.01
    assert not any(f.startswith(("gauge_scale", "r_free_scale")) for f in r.flags), r.flags


def _check_diagnosis(doc, effect):
    assert set(doc) == {"env", "log", "baseline", "noise_floor_mm", "ranking", "considered",
                        "verdict"}
    assert {c["effect"] for c in doc["considered"]} == CANDIDATES
    top = doc["ranking"][0]
    assert top["effect"] == effect, doc["ranking"]
    assert (top["improvement"] >= 0.5
            or top["heldout_score"] <= 1.5 * doc["baseline"]["noise_floor_score"]), top
    # and it gets to the synthesised sensor noise (score 1 = nominal noise), not only to the
    # log's own floor estimate
    assert top["heldout_score"] <= 1.5, top


@pytest.mark.slow
@pytest.mark.parametrize("effect", ["crosstalk", "sensor_nonlinearity"])
def test_single_hidden_effect_ranks_first_and_cuts_error(effect):
    doc, _ = generic.diagnose(_log([effect]), A)
    _check_diagnosis(doc, effect)


def test_recorded_load_is_ignored_by_the_nominal_model_and_used_by_payload(tmp_path):
    """The seed's load tests: the same points under 0, 1 and 2 hung segments, the load a
    recorded column. The nominal replay does not depend on it; payload replays the log (noise
    free) exactly, and the column survives save / load."""
    log = A.synth(3, 2, ["payload"], loads=(0, 1, 2), noise=False)
    assert len(log) == 18 and log.load.tolist() == [0.0] * 6 + [1.0] * 6 + [2.0] * 6
    assert np.array_equal(log.u[:6], log.u[6:12]) and np.array_equal(log.u[:6], log.u[12:])
    M = A.measured(log)
    # more hung weight: the segment stretches (tip z, pointing down, grows by ~0.18 mm per
    # 187 g at rest) and a bent tip is pulled back toward the vertical
    z = M[:, 2].reshape(3, 6)
    assert np.all(z[1] > z[0] + 0.1) and np.all(z[2] > z[1] + 0.1), z
    r = np.linalg.norm(M[:, :2], axis=1).reshape(3, 6)[:, 1::2]
    bent = r[0] > 5.0
    assert bent.any() and np.all(r[1][bent] < r[0][bent] - 1.0), r
    assert np.all(r[2][bent] < r[1][bent] - 0.5), r
    nom = {p.name: p.start for p in A.nominal}
    P = A.simulate(nom, [], log)
    assert np.allclose(P[:6], P[6:12]) and np.allclose(P[:6], P[12:])
    assert np.allclose(P[:6], M[:6], atol=1e-6)
    Pp = A.simulate(nom, [A.make_effect("payload", {"segments": 1.0})], log)
    assert np.allclose(Pp, M, atol=1e-6)
    back = A.load_log(log.save(tmp_path / "loads.csv"))
    assert np.array_equal(back.load, log.load)
    assert np.allclose(A.simulate(nom, [A.make_effect("payload", {})], back), M, atol=1e-4)
    p = tmp_path / "loads.csv"
    lines = p.read_text().splitlines()
    lines[2] = lines[2].rsplit(",", 1)[0] + ",3.000000"
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match="row 3 column load_segments: 3 is not 0, 1 or 2"):
        A.load_log(p)


def test_cli_synth_records_the_loads(tmp_path, capsys):
    from softenvs.cli import main

    out = tmp_path / "loads.csv"
    assert main(["synth", "--env", ENV, "--commands", "2", "--seed", "3", "--effects",
                 "payload", "--loads", "0,2", "--out", str(out)]) == 0
    log = A.load_log(out)
    assert log.load.tolist() == [0.0] * 4 + [2.0] * 4
    assert main(["synth", "--env", ENV, "--commands", "2", "--loads", "0,3",
                 "--out", str(out)]) == 2
    assert main(["synth", "--env", "ScissorDTPM-v0", "--commands", "12", "--loads", "1",
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(e.startswith("softenvs: error:") for e in err)


@pytest.mark.slow
def test_hidden_payload_ranks_first_and_cuts_error():
    """A single-load log cannot tell a hung segment from a softer body (a nominal refit with
    EI, EA and gain scaled down reproduces it to the noise floor); under the seed's several
    recorded loads with the same commands it can: 20 points at 0, 1 and 2 extra segments."""
    doc, _ = generic.diagnose(A.synth(20, 1, ["payload"], loads=(0, 1, 2)), A)
    _check_diagnosis(doc, "payload")


@pytest.mark.slow
def test_deterministic_and_pool_independent():
    log = _log(["crosstalk"], seed=3, n=30)
    again = _log(["crosstalk"], seed=3, n=30)
    assert np.array_equal(A.measured(log), A.measured(again))
    d1, _ = generic.diagnose(log, A, processes=2)
    d2, _ = generic.diagnose(again, A, processes=1)
    assert json.dumps(d1, sort_keys=True) == json.dumps(d2, sort_keys=True)
    other = _log(["crosstalk"], seed=4, n=30)
    assert not np.array_equal(A.measured(log), A.measured(other))
