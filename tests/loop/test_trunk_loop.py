"""TrunkArm-v0 in the generic measurement loop (softenvs.loop).

Logs: synth.synth (seed 003 motifs) sampled every 0.5 s: 40 holds of the mixed motifs for the
fast checks, 12 holds of the random motif (36 s of arm time) for the hidden-effect diagnoses,
where every candidate is fitted: a time-stepped (``dynamics``) replay of those costs ~1.5 s,
against ~15 s for 40 mixed holds. Scores are in units of the synthesised sensor noise (motion
capture 0.1 mm per axis, DAQ 2 mV).
"""

import json

import numpy as np
import pytest

from softenvs.loop import adapter_for, generic
from softenvs.robots.trunk_arm.sim import TrunkSimulator

ENV = "TrunkArm-v0"
A = adapter_for(ENV)


def _log(effects=None, seed=1, n=40):
    return A.synth(n, seed, effects)


def _replay_full_sim(log, effects, robot=None, sensors=None):
    """Noise-free replay through the simulator itself (its own strip read-out), as synth
    samples it."""
    sim = TrunkSimulator(robot or A.robot, effects, sensors=sensors)
    sim.reset(np.random.default_rng(0))
    sim.solve_static()
    out, prev = [], None
    for t, u in zip(log.t, log.u):
        if t > sim.t + 1e-12:
            sim.advance(t - sim.t)
        if prev is None or np.any(u != prev):
            sim.command(u)
            prev = u
        sim.solve_static()
        out.append(np.r_[sim.tip_poses()[0].ravel() * 1e3, sim.voltages(noise=False)])
    return np.array(out)


def test_adapter_contract_and_cached_readout_matches_simulator():
    assert {"sensor_nonlinearity", "dynamics"} <= set(A.candidates())  # and any new module
    log = _log(["sensor_nonlinearity"], n=12)
    nom = {p.name: p.start for p in A.nominal}
    nom.update(EI_scale=0.9, R0_scale_2=1.1, gauge_scale_3=0.8)
    eff = A.make_effect("sensor_nonlinearity", {"relax_fraction": [0.2, 0.3, 0.4, 0.1]})
    A.simulate({p.name: p.start for p in A.nominal}, [eff], log)  # fills the mechanics cache
    P = A.simulate(nom, [eff], log)
    robot = A.apply_nominal(nom)
    ref = _replay_full_sim(log, [type(eff)(robot, **eff.to_dict())], robot, A.sensor_spec(nom))
    assert np.allclose(P, ref, atol=1e-9, rtol=0)
    # the synthesised log is the nominal-parameter replay plus the sensor noise
    M = A.measured(log)
    ref0 = _replay_full_sim(log, [A.make_effect("sensor_nonlinearity", {})])
    assert np.sqrt(np.mean((ref0[:, :9] - M[:, :9]) ** 2)) < 1.3 * 0.1
    assert np.sqrt(np.mean((ref0[:, 9:] - M[:, 9:]) ** 2)) < 1.3 * 0.002
    assert np.allclose(A.simulate({p.name: p.start for p in A.nominal},
                                  [A.make_effect("sensor_nonlinearity", {})], log), ref0,
                       atol=1e-9, rtol=0)


def test_save_load_roundtrip_and_bad_input(tmp_path):
    log = _log(n=6)
    p = log.save(tmp_path / "trunk.csv")
    back = A.load_log(p)
    assert np.allclose(back.u, log.u, atol=1e-6) and np.allclose(back.t, log.t, atol=1e-6)
    assert np.allclose(A.measured(back), A.measured(log), atol=1e-6)
    lines = p.read_text().splitlines()
    cells = lines[2].split(",")
    cells[3] = "abc"
    lines[2] = ",".join(cells)
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match="row 3 column u3: not a number"):
        A.load_log(p)
    with pytest.raises(ValueError, match="unknown candidate"):
        generic.diagnose(log, A, candidates=["creep"])
    with pytest.raises(ValueError, match="needs a TrunkLog"):
        generic.calibrate(adapter_for("PaulSegment-v0").synth(4, 0), A)


def test_nominal_fit_of_nominal_log_reaches_noise_floor():
    log = _log()
    r = generic.calibrate(log, A, {})
    floor = A.noise_floor(log)
    fs = generic.floor_score(floor, A.groups)
    assert 0.8 * 0.1 < floor["frames_mm"] < 1.2 * 0.1
    assert 0.8 * 0.002 < floor["strips_V"] < 1.2 * 0.002
    assert r.train_score <= 1.1 * fs and r.heldout_score <= 1.3 * fs, (r.train_score,
                                                                       r.heldout_score, fs)
    assert all(abs(v - 1) < 0.05 for v in r.nominal.values()), r.nominal


def _check_diagnosis(doc, effect):
    assert set(doc) == {"env", "log", "baseline", "noise_floor_mm", "ranking", "considered",
                        "verdict"}
    assert {c["effect"] for c in doc["considered"]} == set(A.candidates())
    top = doc["ranking"][0]
    assert top["effect"] == effect, doc["ranking"]
    assert (top["improvement"] >= 0.5
            or top["heldout_score"] <= 1.5 * doc["baseline"]["noise_floor_score"]), top
    assert top["heldout_score"] <= 1.5, top  # back to the synthesised noise


@pytest.mark.slow
@pytest.mark.parametrize("effect", ["sensor_nonlinearity", "dynamics"])
def test_single_hidden_effect_ranks_first_and_cuts_error(effect):
    doc, _ = generic.diagnose(A.synth(12, 1, [effect], motif="random"), A)
    _check_diagnosis(doc, effect)


@pytest.mark.slow
def test_sensor_nonlinearity_does_not_help_on_a_nominal_log():
    doc, _ = generic.diagnose(_log(), A, candidates=["sensor_nonlinearity"])
    assert doc["ranking"][0]["improvement"] < 0.05, doc["ranking"]
    assert {c["effect"]: c["why"] for c in doc["considered"]}["dynamics"].startswith("not tried")


@pytest.mark.slow
def test_trunk_deterministic():
    log = _log(["sensor_nonlinearity"], seed=2, n=20)
    a = generic.calibrate(log, A, {"sensor_nonlinearity": {}})
    b = generic.calibrate(_log(["sensor_nonlinearity"], seed=2, n=20),
                          adapter_for(ENV), {"sensor_nonlinearity": {}})
    assert json.dumps(a.to_dict(), sort_keys=True) == json.dumps(b.to_dict(), sort_keys=True)

