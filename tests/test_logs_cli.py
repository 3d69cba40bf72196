"""Canonical logs, the korn2026 importer, malformed input, and the CLI's exit codes."""

from pathlib import Path

import numpy as np
import pytest

from softenvs.cli import main
from softenvs.effects import REGISTRY
from softenvs.logs import LogError, load_log, save_korn_raw
from softenvs.replay import synth
from softenvs.robots.pneumatic.spec import RobotSpec
from softenvs.sim.simulator import Simulator

REAL = Path(__file__).resolve().parents[2] / "shared" / "data" / "korn2026"
REAL_LOGS = sorted(REAL.glob("*.csv")) if REAL.is_dir() else []


@pytest.fixture(scope="module")
def small_log():
    r = RobotSpec()
    return synth(Simulator(r, [REGISTRY["creep"](r)]), "SoftPneumatic2Seg-v0", 20, 3)


def test_canonical_round_trip(tmp_path, small_log):
    p = small_log.save(tmp_path / "a.csv")
    back = load_log(p)
    assert back.roles == ["proximal_tip", "distal_tip"]
    np.testing.assert_allclose(back.u, small_log.u, atol=1e-6)
    np.testing.assert_allclose(back.positions(), small_log.positions(), atol=1e-6)
    assert back.meta["units"]["positions"] == "mm"


def test_korn_raw_roles_come_from_the_data(tmp_path, small_log):
    p = save_korn_raw(small_log, tmp_path / "k.csv")
    back = load_log(p)
    assert back.meta["sensor_roles"] == {"base": "0B", "proximal_tip": "0C", "distal_tip": "0A"}
    np.testing.assert_allclose(back.positions(), small_log.positions(), atol=1e-4)
    # swap the letters: the roles follow the geometry, not the names
    text = p.read_text().replace("0A_", "QQ_").replace("0C_", "0A_").replace("QQ_", "0C_")
    (tmp_path / "s.csv").write_text(text)
    swapped = load_log(tmp_path / "s.csv")
    assert swapped.meta["sensor_roles"]["distal_tip"] == "0C"
    np.testing.assert_allclose(swapped.positions(), back.positions())


@pytest.mark.skipif(not REAL_LOGS, reason="shared/data/korn2026 not present")
@pytest.mark.parametrize("path", REAL_LOGS, ids=lambda p: p.name)
def test_real_logs_import(path):
    log = load_log(path)
    roles = log.meta["sensor_roles"]
    assert roles["base"] == "0B" and roles["proximal_tip"] == "0C" and roles["distal_tip"] == "0A"
    d = np.linalg.norm(log.pos["proximal_tip"], axis=1).mean()
    assert 50 < d < 65  # the README: proximal tip about 57 mm from the base sensor


def _bad(tmp_path, small_log, mutate):
    p = save_korn_raw(small_log, tmp_path / "k.csv")
    lines = p.read_text().splitlines()
    lines = mutate(lines)
    (tmp_path / "bad.csv").write_text("\n".join(lines) + "\n")
    return tmp_path / "bad.csv"


@pytest.mark.parametrize("mutate,match", [
    (lambda L: [L[0].replace("0A_pos_y", "zz")] + L[1:], "missing column"),
    (lambda L: L[:5] + [L[5].replace("0.0", "nan", 1)] + L[6:], "row 6"),
    (lambda L: L[:5] + [L[5].replace("0.0", "abc", 1)] + L[6:], "not a number"),
    (lambda L: L[:3] + [L[2]] + L[3:], "time does not increase"),
    (lambda L: [L[0]], "no data rows"),
    (lambda L: L[:1] + [",".join(c if i != 1 else "3.0" for i, c in enumerate(x.split(",")))
                        for x in L[1:]], "outside"),
])
def test_malformed_input_one_line_error(tmp_path, small_log, mutate, match, capsys):
    bad = _bad(tmp_path, small_log, mutate)
    with pytest.raises(LogError, match=match) as ei:
        load_log(bad)
    assert "\n" not in str(ei.value) and "bad.csv" in str(ei.value)
    assert main(["compare", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_static_sensor_is_refused(tmp_path, small_log):
    small_log.pos["distal_tip"][:] = small_log.pos["distal_tip"][0]
    p = save_korn_raw(small_log, tmp_path / "k.csv")
    with pytest.raises(LogError, match="never moves"):
        load_log(p)


def test_empty_file(tmp_path):
    (tmp_path / "e.csv").write_text("")
    assert main(["diagnose", str(tmp_path / "e.csv"), "--json", str(tmp_path / "o.json")]) == 2
    assert not (tmp_path / "o.json").exists()


def test_cli_synth_replay_calibrate_and_model_file(tmp_path):
    import gymnasium as gym
    import json

    log = tmp_path / "d.csv"
    assert main(["synth", "--effects", "delay", "--commands", "40", "--seed", "1",
                 "--out", str(log)]) == 0
    assert main(["replay", str(log), "--out", str(tmp_path / "r.csv")]) == 0
    assert load_log(tmp_path / "r.csv").u.shape == load_log(log).u.shape
    assert main(["calibrate", str(log), "--effects", "+delay", "--out", str(tmp_path / "m.yaml"),
                 "--json", str(tmp_path / "m.json")]) == 0
    doc = json.loads((tmp_path / "m.json").read_text())
    assert doc["effects"] == ["delay"]
    assert set(doc["per_sensor_heldout_rmse_mm"]) == {"proximal_tip", "distal_tip"}
    # without creep, any delay in (0, 0.5 s] shows the same samples at 0.5 s spacing
    assert 0 < doc["params"]["delay.delay_s"]["value"] <= 0.5
    assert doc["heldout_rmse_mm"] < 0.15
    # the model file reproduces the fit: robot, effects and mounting transform
    assert main(["compare", str(log), "--model", str(tmp_path / "m.yaml"),
                 "--json", str(tmp_path / "c.json")]) == 0
    cmp = json.loads((tmp_path / "c.json").read_text())
    assert cmp["rmse_mm"] < 0.15
    env = gym.make("SoftPneumatic2Seg-v0", model=str(tmp_path / "m.yaml"))
    assert [e.name for e in env.unwrapped.sim.effects] == ["delay"]
    assert main(["calibrate", str(log), "--effects", "+backlash", "--out", "x.yaml"]) == 2
