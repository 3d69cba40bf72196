"""The CLI on a robot outside the pneumatic machinery (PaulSegment-v0 through softenvs.loop)."""

import json

from softenvs.cli import main


def test_synth_calibrate_diagnose_for_paul(tmp_path, capsys):
    log = tmp_path / "p.csv"
    assert main(["synth", "--env", "PaulSegment-v0", "--effects", "crosstalk", "--commands",
                 "12", "--seed", "2", "--out", str(log)]) == 0
    assert log.is_file() and log.with_suffix(".json").is_file()
    out = tmp_path / "fit.yaml"
    js = tmp_path / "fit.json"
    assert main(["calibrate", str(log), "--env", "PaulSegment-v0", "--effects", "crosstalk",
                 "--out", str(out), "--json", str(js)]) == 0
    doc = json.loads(js.read_text())
    assert doc["env"] == "PaulSegment-v0" and doc["effects"] == ["crosstalk"]
    assert set(doc["per_sensor_heldout_rmse"]) == {"tip_mm", "sensors_V"}
    assert "crosstalk.gain" in doc["params"] and "EI_scale" in doc["params"]
    assert out.read_text().startswith("format: softenvs-model/1")  # gym.make(model=) loads it
    dj = tmp_path / "d.json"
    assert main(["diagnose", str(log), "--env", "PaulSegment-v0", "--json", str(dj)]) == 0
    d = json.loads(dj.read_text())
    assert set(d) == {"env", "log", "baseline", "noise_floor_mm", "ranking", "considered",
                      "verdict", "data_checks"}
    ts = d["data_checks"]["time_stamps"]  # softenvs.timestamps: the synth's even 2.5 s rows
    assert ts["repeats"] is False and ts["replaced_by_period"] is False and not ts["uneven"]
    assert {r["effect"] for r in d["ranking"]} == {"crosstalk", "payload", "sensor_nonlinearity"}


def test_missing_log_and_bad_effect_exit_2(tmp_path, capsys):
    assert main(["compare", str(tmp_path / "x.csv"), "--env", "PaulSegment-v0"]) == 2
    assert "no such log file" in capsys.readouterr().err
    assert main(["calibrate", str(tmp_path / "x.csv"), "--env", "PaulSegment-v0", "--effects",
                 "+crosstalk", "--out", str(tmp_path / "m.yaml")]) == 2
    assert main(["synth", "--env", "TrunkArm-v0", "--effects", "bogus", "--out",
                 str(tmp_path / "t.csv")]) == 2
    err = capsys.readouterr().err
    assert "unknown effect 'bogus'" in err and "Traceback" not in err
    assert not (tmp_path / "t.csv").exists()
