"""ScissorDTPM-v0 in the generic measurement loop (softenvs.loop).

Logs: synth.synth (seed 002 protocol: uniform PWM pairs in [1100, 1700] us, six load blocks
0-300 g, a 2 s hold and one sample per command). 30 commands for the fast checks, 12 (two per
load block, the protocol's minimum; the last 2 held out) for the hidden-effect diagnoses, where
every candidate is fitted (5 fits of up to 50 steps, ~25-50 s per diagnosis on 2 cores; clearance
with approach="bidirectional", 24 rows, ~60 s). Scores are in units of the rig's
stated noise (motion capture 0.1 mm per axis, a 12-bit encoder count's uniform RMS 0.0254 deg,
gravity sensor 0.5 g).
"""

import json

import numpy as np
import pytest

from softenvs.loop import adapter_for, generic
from softenvs.robots.scissor_dtpm.synth import synth

ENV = "ScissorDTPM-v0"
A = adapter_for(ENV)
NOM = {p.name: p.start for p in A.nominal}


def test_adapter_contract_and_replay_matches_synth():
    assert set(A.candidates()) == {"clearance", "compliance", "payload", "quantization"}
    assert [g.key for g in A.groups] == ["platform_mm", "encoders_deg", "load_g"]
    for effects in (None, ["quantization"], ["payload"], ["compliance"], ["clearance"]):
        log = synth(12, 3, effects, noise=False)
        effs = [A.make_effect(n, {"mass_kg": 0.30} if n == "payload" else {})
                for n in (effects or [])]
        P = A.simulate(NOM, effs, log)
        # the same solves up to the static solver's tolerance (its chord Hessian carries over)
        assert np.allclose(P, A.measured(log), atol=1e-6, rtol=0), effects
    # the frame offsets shift the platform only; a horn offset moves the platform, not encoders
    log = synth(12, 3)
    P0 = A.simulate(NOM, [], log)
    P1 = A.simulate(dict(NOM, platform_dx_mm=1.5, platform_dy_mm=-2.0), [], log)
    assert np.allclose(P1 - P0, [1.5, -2.0, 0, 0, 0], atol=1e-12)
    P2 = A.simulate(dict(NOM, servo1_offset_deg=0.5), [], log)
    assert np.abs(P2[:, :2] - P0[:, :2]).max() > 1.0
    assert np.abs(P2[:, 2:4] - P0[:, 2:4]).max() < 1e-3
    # noise: the synthesised log is the noise-free replay plus the stated sensor noise
    M = A.measured(log)
    assert 0.5 * 0.1 < np.sqrt(np.mean((P0[:, :2] - M[:, :2]) ** 2)) < 1.6 * 0.1
    with pytest.raises(ValueError, match="unknown nominal parameter"):
        A.simulate({"l0_scale": 1.0}, [], log)


def test_save_load_roundtrip_and_bad_input(tmp_path):
    log = synth(12, 4, ["payload", "quantization"])
    p = log.save(tmp_path / "dtpm.csv")
    back = A.load_log(p)
    assert np.allclose(back.u, log.u, atol=1e-6) and np.allclose(back.t, log.t, atol=1e-6)
    assert np.allclose(A.measured(back), A.measured(log), atol=1e-6)
    assert back.meta["effects"] == log.meta["effects"] and back.meta["env"] == ENV
    assert A.noise_floor(back) == pytest.approx(A.noise_floor(log), rel=1e-3, abs=1e-9)
    lines = p.read_text().splitlines()
    cells = lines[2].split(",")
    cells[2] = "abc"
    lines[2] = ",".join(cells)
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match="row 3 column u2: not a number"):
        A.load_log(p)
    cells[2] = "1800"
    lines[2] = ",".join(cells)
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match="row 3 column u2: PWM 1800.0 us outside"):
        A.load_log(p)
    with pytest.raises(ValueError, match="no such log file"):
        A.load_log(tmp_path / "missing.csv")
    with pytest.raises(ValueError, match="unknown candidate"):
        generic.diagnose(log, A, candidates=["creep"])
    with pytest.raises(ValueError, match="needs a ScissorLog"):
        generic.calibrate(adapter_for("PaulSegment-v0").synth(4, 0), A)
    with pytest.raises(ValueError, match="at least 12 commands"):
        generic.calibrate(synth(8, 0), A)


def test_nominal_fit_of_nominal_log_reaches_noise_floor():
    log = synth(30, 1)
    r = generic.calibrate(log, A, {})
    floor = A.noise_floor(log)
    fs = generic.floor_score(floor, A.groups)
    assert floor == {"platform_mm": 0.1, "encoders_deg": 0.0, "load_g": 0.0}
    assert r.train_score <= 1.1 * fs and r.heldout_score <= 1.3 * fs, (r.train_score,
                                                                       r.heldout_score, fs)
    assert r.heldout_rmse["platform_mm"] <= 1.3 * np.sqrt(2) * 0.1, r.heldout_rmse
    n = r.nominal
    assert abs(n["platform_dx_mm"]) < 0.1 and abs(n["platform_dy_mm"]) < 0.1, n
    assert abs(n["servo1_offset_deg"]) < 0.02 and abs(n["servo2_offset_deg"]) < 0.02, n


def test_frame_and_horn_offsets_are_recovered():
    true = dict(NOM, platform_dx_mm=3.0, platform_dy_mm=-4.0, servo1_offset_deg=0.6,
                servo2_offset_deg=-0.4)
    log = synth(30, 5)
    clean = A.simulate(true, [], log)
    log.pos["platform"][:, :2] = clean[:, :2] + (log.pos["platform"][:, :2]
                                                 - A.simulate(NOM, [], log)[:, :2])
    r = generic.calibrate(log, A, {})
    for k in ("platform_dx_mm", "platform_dy_mm"):
        assert abs(r.nominal[k] - true[k]) < 0.2, r.nominal
    for k in ("servo1_offset_deg", "servo2_offset_deg"):
        assert abs(r.nominal[k] - true[k]) < 0.02, r.nominal
    assert r.heldout_rmse["platform_mm"] <= 1.3 * np.sqrt(2) * 0.1, r.heldout_rmse


def test_dtpm_deterministic():
    a = generic.calibrate(synth(18, 2, ["quantization"]), A, {"quantization": {}})
    b = generic.calibrate(synth(18, 2, ["quantization"]), adapter_for(ENV), {"quantization": {}})
    assert json.dumps(a.to_dict(), sort_keys=True) == json.dumps(b.to_dict(), sort_keys=True)
    assert not np.array_equal(synth(18, 2).pos["platform"], synth(18, 3).pos["platform"])


def _check_diagnosis(doc, effect):
    assert set(doc) == {"env", "log", "baseline", "noise_floor_mm", "ranking", "considered",
                        "verdict"}
    assert {c["effect"] for c in doc["considered"]} == set(A.candidates())
    top = doc["ranking"][0]
    assert top["effect"] == effect, doc["ranking"]
    # first by the loop's own standard (more than 5 % better than the baseline), not by a tie
    assert doc["considered"][0]["why"].startswith("ranked first"), doc["considered"][0]
    assert (top["improvement"] >= 0.5
            or top["heldout_score"] <= 1.5 * doc["baseline"]["noise_floor_score"]), top


def test_bidirectional_approach_shows_the_play_where_friction_holds_the_link():
    """The backlash protocol: each target reached from a pre-position 50 us to a random side.
    With clearance the deployed targets (light joint torque) rest on the face the approach
    leaves them on, so a nominal replay misses them by millimetres; without it, it does not."""
    log = synth(12, 1, ["clearance"], approach="bidirectional", noise=False)
    assert len(log) == 24 and log.meta["approach"] == "bidirectional"
    pre, tgt = log.u[0::2], log.u[1::2]
    d = pre - tgt
    assert np.all((np.abs(d) == 50) | (pre == 1100) | (pre == 1700))
    assert (d > 0).any() and (d < 0).any()  # both approach directions
    err = np.linalg.norm(A.simulate(NOM, [], log)[:, :2] - A.measured(log)[:, :2], axis=1)
    # horn offsets absorb the loaded-face sag; what is left is the direction memory
    r = generic.calibrate(log, A, {})
    assert r.train_score > 20 and err.max() > 5.0, (r.train_score, err.max())
    clean = synth(12, 1, approach="bidirectional", noise=False)
    assert np.allclose(A.simulate(NOM, [], clean), A.measured(clean), atol=1e-6)
    with pytest.raises(ValueError, match="approach must be"):
        synth(12, 1, approach="sideways")


@pytest.mark.slow
@pytest.mark.parametrize("effect", ["clearance", "compliance", "payload", "quantization"])
def test_single_hidden_effect_ranks_first_and_cuts_error(effect):
    """clearance is logged with the backlash protocol (approach="bidirectional"): in the direct
    protocol at 0 g the links rest on their loaded face and the play is a horn offset the nominal
    offsets absorb (baseline already at the noise floor). Its friction_Nm is a switch parameter
    (the cost is piecewise constant in it), searched between the hold torques: the fit must move
    it from its 1 N m start to within 0.5 N m of the truth (2.5) and recover the play (0.04 rad).
    The bracket is in the fitted replay's hold torques, which shift with the play state, so it
    need not contain the truth exactly."""
    approach = "bidirectional" if effect == "clearance" else "direct"
    doc, extras = generic.diagnose(synth(12, 1, [effect], approach=approach), A)
    _check_diagnosis(doc, effect)
    if effect == "clearance":
        p = extras["fits"]["clearance"].params
        assert abs(p["clearance.play_rad"]["value"] - 0.04) < 0.004, p
        f = p["clearance.friction_Nm"]  # start 1 N m; hold torques span ~1.7-4 N m
        assert f["identified"] and f["bracket"][0] <= f["value"] <= f["bracket"][1], f
        assert abs(f["value"] - 2.5) < 0.5, f


def test_synth_cli_approach_writes_the_backlash_protocol(tmp_path, capsys):
    from softenvs.cli import main

    direct, both = tmp_path / "d.csv", tmp_path / "b.csv"
    for out, extra in ((direct, []), (both, ["--approach", "bidirectional"])):
        assert main(["synth", "--env", ENV, "--commands", "6", "--seed", "2", "--effects", "clearance",
                     "--out", str(out), *extra]) == 0
    d, b = A.load_log(direct), A.load_log(both)
    assert len(b) == 2 * len(d)  # a pre-position row before every target
    np.testing.assert_array_equal(b.u[1::2], d.u)  # the same targets, in order
    assert np.all(np.abs(b.u[0::2] - b.u[1::2]) == 50)  # pre-positioned 50 us to either side
    capsys.readouterr()
    assert main(["synth", "--env", "PaulSegment-v0", "--commands", "2", "--approach", "bidirectional",
                 "--out", str(tmp_path / "p.csv")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--approach is for ScissorDTPM-v0" in err[0]
