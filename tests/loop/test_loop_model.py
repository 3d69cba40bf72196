"""Channel-loop robots: calibrate -> model file -> gym.make(model=) / replay / compare.

For PaulSegment-v0, TrunkArm-v0 and ScissorDTPM-v0: a synthesised log with one hidden effect is
calibrated through the CLI; the model file (softenvs-model/1 with ``nominal``) rebuilds the env
with the fitted values, ``replay`` writes a log in the robot's format whose held-out score is the
calibration's, and ``compare`` shows the error fall from the nominal model to the fitted one.
"""

import json

import gymnasium as gym
import numpy as np
import pytest
import yaml

import softenvs  # noqa: F401  (registers the envs)
from softenvs.cli import main
from softenvs.loop import adapter_for, generic

CASES = {  # env: (hidden effect, commands): a few seconds of calibration each
    "PaulSegment-v0": ("crosstalk", 12),
    "TrunkArm-v0": ("sensor_nonlinearity", 8),
    "ScissorDTPM-v0": ("payload", 24),
}


@pytest.fixture(scope="module", params=sorted(CASES))
def calibrated(request, tmp_path_factory):
    env = request.param
    eff, n = CASES[env]
    d = tmp_path_factory.mktemp(env.split("-")[0])
    log, model = d / "log.csv", d / "model.yaml"
    assert main(["synth", "--env", env, "--effects", eff, "--commands", str(n), "--seed", "1",
                 "--out", str(log)]) == 0
    assert main(["compare", str(log), "--env", env, "--json", str(d / "before.json")]) == 0
    assert main(["calibrate", str(log), "--env", env, "--effects", eff, "--out", str(model),
                 "--json", str(d / "fit.json")]) == 0
    return env, d, log, model, json.loads((d / "fit.json").read_text())


def test_model_file_is_softenvs_model_1_with_the_fit(calibrated):
    env, d, log, model, fit = calibrated
    doc = yaml.safe_load(model.read_text())
    assert doc["format"] == "softenvs-model/1" and doc["env"] == env
    ad = adapter_for(env)
    assert set(doc["nominal"]) == {p.name for p in ad.nominal}
    for k, v in doc["nominal"].items():  # the fitted values, not the starts
        assert v == pytest.approx(fit["params"][k]["value"])
    assert list(doc["effects"]) == fit["effects"] == [CASES[env][0]]
    assert doc["provenance"]["heldout_score"] == pytest.approx(fit["heldout_score"])


def test_replay_writes_the_robots_log_and_reproduces_the_heldout_score(calibrated):
    env, d, log, model, fit = calibrated
    out = d / "sim.csv"
    assert main(["replay", str(log), "--env", env, "--model", str(model), "--out",
                 str(out)]) == 0
    ad = adapter_for(env)
    real, sim = ad.load_log(log), ad.load_log(out)  # the robot's own loader reads it back
    assert type(sim) is type(real) and np.array_equal(sim.u, real.u)
    held = ~generic.split_mask(real, ad, 0.8)
    err = ad.measured(sim) - ad.measured(real)
    assert generic.score(err[held], ad.groups) == pytest.approx(fit["heldout_score"], rel=1e-3)
    # the calibrated model is right up to about the sensor noise on held-out data
    assert fit["heldout_score"] < 2.0


def test_compare_error_falls_after_calibration_with_a_report(calibrated):
    env, d, log, model, fit = calibrated
    html, after = d / "r.html", d / "after.json"
    assert main(["compare", str(log), "--env", env, "--model", str(model), "--json", str(after),
                 "--report", str(html)]) == 0
    b, a = json.loads((d / "before.json").read_text()), json.loads(after.read_text())
    assert a["score"] < 0.2 * b["score"]
    assert a["heldout_score"] == pytest.approx(fit["heldout_score"], rel=1e-6)
    ad = adapter_for(env)
    assert [r["channel"] for r in a["channels"]] == ad.channel_names()
    for r in a["channels"]:  # the channel's unit and noise units agree
        assert r["rmse_noise"] == pytest.approx(r["rmse"] / r["sigma"])
    text = html.read_text()
    assert text.count("<img src='data:image/png;base64,") == 2 and "noise units" in text


def test_gym_make_model_builds_the_fitted_env(calibrated):
    env_id, d, log, model, fit = calibrated
    env = gym.make(env_id, model=str(model), noise=False).unwrapped
    ad = adapter_for(env_id)
    vals = {k: fit["params"][k]["value"] for k in (p.name for p in ad.nominal)}
    eff = {e.name: e for e in env.sim.effects}
    assert set(eff) == {CASES[env_id][0]}
    real = ad.load_log(log)
    pred = ad.simulate(vals, list(env.sim.effects), real)
    env.reset(seed=0)
    if env_id == "PaulSegment-v0":
        assert env.robot.segment.EI == pytest.approx(ad.robot.segment.EI * vals["EI_scale"])
        env.settle_time = float(real.meta["hold_s"])
        for k in range(4):  # the env steps as the replay does: tip (m) and cord voltages
            obs = env.step(real.u[k].astype(np.float32))[0]
            np.testing.assert_allclose(obs[3:6] * 1e3, pred[k, :3], atol=1e-6)
            np.testing.assert_allclose(obs[:3], pred[k, 3:], atol=1e-6)
    elif env_id == "TrunkArm-v0":
        seg = env.robot.segments[0]
        assert seg.EA == pytest.approx(ad.robot.segments[0].EA * vals["EA_scale"])
        assert env.sim.sensors.R0_ohm[0] == pytest.approx(ad.sensor_spec(vals).R0_ohm[0])
        u = real.u[np.r_[True, np.any(np.diff(real.u, axis=0) != 0, axis=1)]][:3]
        k = np.flatnonzero(np.r_[True, np.any(np.diff(real.u, axis=0) != 0, axis=1)])[:3]
        for ui, ki in zip(u, k):  # quasi-static frames: the pose of each new command
            env.step(ui.astype(np.float32))
            np.testing.assert_allclose(env.sim.tip_poses()[0].ravel() * 1e3, pred[ki, :9],
                                       atol=1e-6)
    else:
        sim = env.sim
        assert sim.horn_offset == pytest.approx(np.deg2rad([vals["servo1_offset_deg"],
                                                            vals["servo2_offset_deg"]]))
        assert sim.frame_offset * 1e3 == pytest.approx([vals["platform_dx_mm"],
                                                        vals["platform_dy_mm"]])
        # the model's payload is the heaviest block's load: compare with the last block
        last = np.array_split(np.arange(len(real)), 6)[-1]
        obs = env.step(real.u[last[0]].astype(np.float32))[0]
        np.testing.assert_allclose(obs[:2] * 1e3, pred[last[0], :2], atol=1e-6)
        np.testing.assert_allclose(np.rad2deg(obs[2:4]), pred[last[0], 2:4], atol=1e-6)
        assert obs[4] * 1e3 == pytest.approx(pred[last[0], 4])


def _one_line_exit_2(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("softenvs: error:") and "\n" not in err and "Traceback" not in err
    return err


def test_bad_model_files_exit_2_with_one_line(tmp_path, capsys):
    log = tmp_path / "p.csv"
    assert main(["synth", "--env", "PaulSegment-v0", "--commands", "4", "--out", str(log)]) == 0
    good = {"format": "softenvs-model/1", "env": "PaulSegment-v0",
            "nominal": {"EI_scale": 1.1}, "effects": {}}
    bad = {
        "yaml": "format: [unclosed",
        "format": yaml.safe_dump({**good, "format": "softenvs-loop-fit/1"}),
        "env": yaml.safe_dump({**good, "env": "TrunkArm-v0"}),
        "name": yaml.safe_dump({**good, "nominal": {"EI_scal": 1.0}}),
        "bound": yaml.safe_dump({**good, "nominal": {"EI_scale": 50.0}}),
        "number": yaml.safe_dump({**good, "nominal": {"EI_scale": "stiff"}}),
        "effect": yaml.safe_dump({**good, "effects": {"creep": {}}}),
        "param": yaml.safe_dump({**good, "effects": {"crosstalk": {"gain": "x"}}}),
        "flagship": yaml.safe_dump({"format": "softenvs-model/1", "env": "PaulSegment-v0",
                                    "robot": {}, "measurement": {}, "effects": {}}),
    }
    want = {"yaml": "not valid YAML", "format": "not a softenvs model file",
            "env": "is a model of TrunkArm-v0", "name": "unknown nominal parameter",
            "bound": "outside", "number": "must be a number", "effect": "unknown effect",
            "param": "effect 'crosstalk'", "flagship": "needs a 'nominal' mapping"}
    for key, text in bad.items():
        f = tmp_path / f"{key}.yaml"
        f.write_text(text)
        for cmd in (["replay", str(log), "--out", str(tmp_path / "o.csv")],
                    ["compare", str(log)]):
            err = _one_line_exit_2(capsys, cmd + ["--env", "PaulSegment-v0", "--model", str(f)])
            assert want[key] in err, (key, err)
        with pytest.raises(ValueError, match=want[key].split("'")[0]):
            gym.make("PaulSegment-v0", model=str(f))
    assert not (tmp_path / "o.csv").exists()
    _one_line_exit_2(capsys, ["compare", str(log), "--env", "PaulSegment-v0", "--model",
                              str(tmp_path / "missing.yaml")])
    f = tmp_path / "good.yaml"
    f.write_text(yaml.safe_dump(good))
    with pytest.raises(ValueError, match="not both"):
        from softenvs.robots.paul_segment.spec import RobotSpec

        gym.make("PaulSegment-v0", model=str(f), robot=RobotSpec())
    env = gym.make("PaulSegment-v0", model=str(f)).unwrapped  # missing nominals: their start
    assert env.robot.segment.EI == pytest.approx(1.1 * RobotSpec().segment.EI)
    assert env.robot.segment.EA == RobotSpec().segment.EA


def test_diagnose_holds_the_model_files_effects(calibrated):
    env, d, log, model, fit = calibrated
    if env != "PaulSegment-v0":
        pytest.skip("one robot is enough for the CLI plumbing (the others cost a minute)")
    js = d / "diag.json"
    assert main(["diagnose", str(log), "--env", env, "--model", str(model), "--json",
                 str(js)]) == 0
    doc = json.loads(js.read_text())
    held = [c["effect"] for c in doc["considered"] if c["why"] == "already in the model"]
    assert held == ["crosstalk"] and "crosstalk" not in {r["effect"] for r in doc["ranking"]}
    # the baseline is the file's model refitted: about as good as the calibration
    assert doc["baseline"]["heldout_score"] <= 1.05 * fit["heldout_score"]


def test_a_loop_robot_model_is_refused_by_the_pneumatic_env(calibrated):
    env_id, d, log, model, fit = calibrated
    with pytest.raises(ValueError, match=f"is a model of {env_id}, not of a pneumatic manipulator"):
        gym.make("SoftPneumatic2Seg-v0", model=str(model))
