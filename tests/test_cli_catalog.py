"""``softenvs --version``, ``softenvs list``, ``softenvs models export`` and ``--env`` taken
from the log's sidecar."""

import json
import subprocess
import sys

import mujoco

from softenvs import ENVS, __version__
from softenvs.cli import main


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"softenvs {__version__}"


def test_list_names_every_env_with_its_action_unit_and_every_effect_parameter(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for env_id in ENVS:
        assert env_id in out
    for unit in ("bar", "ms", "kPa", "us"):  # the action units of the six envs
        assert f"] {unit}," in out
    # every effect of the DTPM with each parameter's unit and bounds
    assert "play_rad (rad, default 0.04, [0.0001, 0.2])" in out
    assert "delay_s (s, default 0.5, [0, 5])" in out


def test_list_effects_of_one_env_and_an_unknown_env(capsys):
    assert main(["list", "effects", "--env", "TrunkArm-v0"]) == 0
    out = capsys.readouterr().out
    assert "sensor_nonlinearity" in out and "creep" not in out and "envs:" not in out
    assert main(["list", "effects", "--env", "Nope-v0"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and all(e in err for e in ENVS)


def test_models_export_writes_loadable_menagerie_folders_and_refuses_to_overwrite(tmp_path, capsys):
    assert main(["models", "export", str(tmp_path / "m")]) == 0
    scenes = sorted((tmp_path / "m").glob("*/scene.xml"))
    assert len(scenes) == 6
    for s in scenes:
        m = mujoco.MjModel.from_xml_path(str(s))
        assert m.key("home").id >= 0
        assert (s.parent / "LICENSE").is_file() and (s.parent / "README.md").is_file()
    before = (scenes[0].parent / "robot.xml").read_bytes()
    (scenes[0].parent / "robot.xml").write_text("mine")
    capsys.readouterr()
    assert main(["models", "export", str(tmp_path / "m")]) == 2
    assert "--force" in capsys.readouterr().err
    assert (scenes[0].parent / "robot.xml").read_text() == "mine"  # nothing replaced
    assert main(["models", "export", str(tmp_path / "m"), "--force"]) == 0
    assert (scenes[0].parent / "robot.xml").read_bytes() == before


def test_env_defaults_to_the_sidecars_env(tmp_path):
    log = tmp_path / "paul.csv"
    assert main(["synth", "--env", "PaulSegment-v0", "--commands", "3", "--out", str(log)]) == 0
    assert json.loads(log.with_suffix(".json").read_text())["env"] == "PaulSegment-v0"
    # no --env: the PAUL log is compared against the PAUL model, not the flagship
    r = subprocess.run([sys.executable, "-m", "softenvs.cli", "compare", str(log)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "noise units" in r.stdout  # the channel loop's output (cord voltages)


def test_progress_lines_when_output_is_not_a_terminal(capsys):
    """Redirected output still shows progress: timestamped lines with an ETA once a total is
    known, a heartbeat for stages that report none, nothing for a stage that ends at once."""
    import time

    from softenvs.cli import _Lines

    with _Lines("quick", every_s=0.2):
        pass
    assert capsys.readouterr().err == ""
    with _Lines("fitting", every_s=0.05) as lines:
        for i in range(4):
            time.sleep(0.06)
            lines.cb(i + 1, 8, f"candidate {i + 1}")
    err = capsys.readouterr().err.splitlines()
    assert any("candidate" in e and "s left" in e and "/8" in e for e in err), err
    assert err[-1].startswith("[") and "fitting: done after" in err[-1]
    with _Lines("replaying", every_s=0.05):
        time.sleep(0.2)
    assert "replaying: running" in capsys.readouterr().err
