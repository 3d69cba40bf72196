"""Several logs of one robot (issue #12 item 4): ``calibrate LOG1 LOG2`` fits one robot (shared
nominal parameters) with each log's own mounting and held-out part; ``compare LOG --model M`` on a
log the model was not fitted on refits only that log's mounting.

Three short synthetic logs (20 commands each) of one robot that differs from the spec (segment 1
30 % stiffer, segment 2's chambers 20 % weaker), each seen through a different mounting of the
base sensor (centimetres and up to 1 rad apart)."""

import json

import numpy as np
import pytest

from softenvs.cli import main
from softenvs.fit import Calibrator, apply_nominal, noise_floor_mm
from softenvs.logs import load_log
from softenvs.replay import replay, synth
from softenvs.robots.pneumatic.spec import RobotSpec
from softenvs.sim.simulator import Measurement, Simulator

ENV = "SoftPneumatic2Seg-v0"
TRUE = {"EI_scale_1": 1.3, "gain_scale_2": 0.8}
MOUNTS = [Measurement(np.array([0.02, -0.01, 0.005]), np.array([0.1, -0.2, 0.3])),
          Measurement(np.array([-0.015, 0.03, 0.01]), np.array([-0.3, 0.1, 1.0])),
          Measurement(np.array([0.005, 0.02, -0.03]), np.array([0.6, 0.4, -0.5]))]


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("multilog")
    robot = apply_nominal(RobotSpec(), TRUE)
    paths = []
    for i, m in enumerate(MOUNTS):
        p = d / f"day{i + 1}.csv"
        synth(Simulator(robot, [], m), ENV, 20, seed=i + 1).save(p)
        paths.append(p)
    return paths


@pytest.fixture(scope="module")
def joint(logs):
    """calibrate day1 day2 (nominal model): the JSON document and the model file."""
    out, js = logs[0].parent / "m.yaml", logs[0].parent / "m.json"
    assert main(["calibrate", str(logs[0]), str(logs[1]), "--env", ENV, "--effects", "none",
                 "--out", str(out), "--json", str(js)]) == 0
    return json.loads(js.read_text()), out


def test_joint_fit_recovers_each_mounting_and_the_shared_robot(logs, joint):
    doc, model = joint
    assert [r["path"] for r in doc["logs"]] == [str(logs[0]), str(logs[1])]
    for r, m, p in zip(doc["logs"], MOUNTS, logs):
        floor = noise_floor_mm(load_log(p))
        assert r["heldout_rmse_mm"] < 1.3 * floor, (r["heldout_rmse_mm"], floor)
        got = r["mounting"]
        assert np.allclose(got["translation_m"], m.translation_m, atol=5e-4), got
        assert np.allclose(got["rotvec_rad"], m.rotvec_rad, atol=0.02), got
    # a quasi-static pressure log fixes each segment's bending per bar (gain / EI); the start
    # (the spec) is 30 % and 25 % off
    v = {k: p["value"] for k, p in doc["params"].items()}
    assert v["EI_scale_1"] / v["gain_scale_1"] == pytest.approx(1.3, rel=0.08)
    assert v["EI_scale_2"] / v["gain_scale_2"] == pytest.approx(1 / 0.8, rel=0.08)
    assert {"mount_translation_x[0]", "mount_translation_x[1]"} <= set(v)
    import yaml

    prov = yaml.safe_load(model.read_text())["provenance"]
    assert [e["path"] for e in prov["logs"]] == [str(logs[0]), str(logs[1])]
    assert prov["train_fraction"] == 0.8


def test_compare_on_another_day_refits_only_its_mounting(logs, joint, capsys, tmp_path):
    _, model = joint
    capsys.readouterr()
    c = tmp_path / "c.json"
    assert main(["compare", str(logs[2]), "--model", str(model), "--json", str(c)]) == 0
    out = capsys.readouterr().out
    assert f"mounting refitted for this log; all other parameters from {model}" in out
    doc = json.loads(c.read_text())
    floor = noise_floor_mm(load_log(logs[2]))
    assert doc["mounting"] == "refitted for this log"
    assert doc["heldout_rmse_mm"] < 1.5 * floor, (doc["heldout_rmse_mm"], floor)
    # without the refit (the model file's mounting, day 1's) the error is centimetres
    from softenvs.cli import _sim_from
    import argparse

    sim = _sim_from(argparse.Namespace(env=ENV, model=str(model)))
    log3 = load_log(logs[2])
    err = replay(sim, log3.t, log3.u) - log3.positions()
    assert np.sqrt(np.mean(np.sum(err**2, axis=-1))) > 10.0
    # a log it was fitted on: the mounting fitted for that log, nothing refitted
    assert main(["compare", str(logs[1]), "--model", str(model), "--json", str(c),
                 "--force"]) == 0
    assert "refitted" not in capsys.readouterr().out
    doc = json.loads(c.read_text())
    assert doc["mounting"] == "fitted with this log (model file)"
    assert doc["rmse_mm"] < 1.5 * noise_floor_mm(load_log(logs[1]))


def test_effect_states_start_at_rest_in_each_log(logs):
    """Creep carries state along a log; the second of two copies replays as the first."""
    log = load_log(logs[0])
    cal = Calibrator([log, log], ENV, RobotSpec(), {"creep": {}})
    a, b = cal.simulate(cal.x0(), {})
    one = Calibrator(log, ENV, RobotSpec(), {"creep": {}})
    assert np.array_equal(a, b)
    assert np.array_equal(a, one.simulate(one.x0(), {})[0])


def test_bad_second_log_exits_2_with_one_line_and_writes_nothing(logs, tmp_path, capsys):
    bad = load_log(logs[1])
    bad.u[100:106, 0] = 2.5  # bar, above the robot's 1.8
    bad.save(tmp_path / "bad.csv")
    out = tmp_path / "m.yaml"
    capsys.readouterr()
    rc = main(["calibrate", str(logs[0]), str(tmp_path / "bad.csv"), "--env", ENV,
               "--out", str(out), "--json", str(tmp_path / "m.json")])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "bad.csv" in err, err
    assert not out.exists() and not (tmp_path / "m.json").exists()
    # an output that is one of the logs (or its sidecar) is refused before any work
    side = logs[1].with_suffix(".json")
    before = side.read_bytes()
    rc = main(["calibrate", str(logs[0]), str(logs[1]), "--env", ENV, "--out", str(out),
               "--json", str(side), "--force"])
    assert rc == 2 and side.read_bytes() == before
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    # the same log twice, --effects auto with several logs: refused in one line
    for argv in ([str(logs[0]), str(logs[0])],
                 [str(logs[0]), str(logs[1]), "--effects", "auto"]):
        assert main(["calibrate", *argv, "--env", ENV, "--out", str(out)]) == 2
        assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not out.exists()


def test_channel_loop_robot_fits_several_logs_jointly(tmp_path, capsys):
    """PaulSegment (no mounting): one set of parameters fitted to two logs, each log's held-out
    score beside the pooled one, which is their sample-weighted combination."""
    for i in (1, 2):
        assert main(["synth", "--env", "PaulSegment-v0", "--commands", "20", "--seed", str(i),
                     "--out", str(tmp_path / f"p{i}.csv")]) == 0
    paths = [str(tmp_path / "p1.csv"), str(tmp_path / "p2.csv")]
    js = tmp_path / "m.json"
    assert main(["calibrate", *paths, "--env", "PaulSegment-v0", "--out",
                 str(tmp_path / "m.yaml"), "--json", str(js)]) == 0
    doc = json.loads(js.read_text())
    assert [r["path"] for r in doc["logs"]] == paths
    for r in doc["logs"]:  # synthetic logs of the nominal robot: within the noise
        assert r["heldout_score"] < 1.5, r
    from softenvs.loop import adapter_for
    from softenvs.loop.generic import split_mask

    ad = adapter_for("PaulSegment-v0")
    n = [int((~split_mask(ad.load_log(p), ad)).sum()) for p in paths]
    pooled = np.sqrt(sum(k * r["heldout_rmse"]["tip_mm"] ** 2 for k, r in zip(n, doc["logs"]))
                     / sum(n))
    assert doc["per_sensor_heldout_rmse"]["tip_mm"] == pytest.approx(pooled, rel=1e-9)
    import yaml

    prov = yaml.safe_load((tmp_path / "m.yaml").read_text())["provenance"]
    assert [e["path"] for e in prov["logs"]] == paths
    capsys.readouterr()
    assert main(["calibrate", *paths, "--env", "PaulSegment-v0", "--effects", "auto",
                 "--out", str(tmp_path / "a.yaml")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not (tmp_path / "a.yaml").exists()
