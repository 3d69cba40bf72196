"""FiberSPA-v0: spaces, reward, seed-004 effect defaults, model files, MJCF export, synth (the
generic contract of every env: tests/test_env_contract.py)."""

from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import softenvs  # noqa: F401  (registers the envs)
from softenvs.robots.fiber_spa import export
from softenvs.robots.fiber_spa import spec as fs
from softenvs.robots.fiber_spa.synth import synth, sweep_protocol

ID = "FiberSPA-v0"
XML = Path(__file__).resolve().parents[2] / "models_xml" / "fiber_spa"


def test_spaces():
    env = gym.make(ID)
    assert env.action_space.shape == (3,) and env.action_space.high.max() == pytest.approx(0.4)
    assert env.observation_space.shape == (10,)


def test_reward_is_minus_the_tip_axis_angle_and_info_has_eq8_angles():
    env = gym.make(ID, noise=False).unwrapped
    env.reset(seed=0)
    obs, r, term, trunc, info = env.step(np.array([0.3, 0.0, 0.0], np.float32))
    axis = env.sim.tip_poses()[1][0][:, 2]
    assert r == pytest.approx(-np.arccos(np.clip(axis @ obs[7:10], -1, 1)))
    assert np.linalg.norm(obs[7:10]) == pytest.approx(1.0)
    assert info["phi_deg"] == pytest.approx(90.0, abs=1.0)  # chamber 1 bends towards +y
    assert info["q_deg"][0] == pytest.approx(info["theta_deg"], rel=1e-6)
    assert not term and not trunc
    # pointing at the tip's own direction is success
    env.goal = axis.copy()
    _, r2, _, _, info2 = env.step(np.array([0.3, 0.0, 0.0], np.float32))
    assert r2 == pytest.approx(0.0, abs=1e-6) and info2["is_success"]


def test_bad_arguments():
    for kw in ({"n_segments": 2}, {"effects": ["crosstalk"]}, {"effects": ["backlash"]},
               {"effects": {"stiffening": 0.5}}):
        with pytest.raises(ValueError):
            gym.make(ID, **kw)


def test_named_effects_get_the_seed_values_and_parameters_override_them():
    effs = {e.name: e for e in gym.make(ID, effects=["quantization", "asymmetry"]).unwrapped.sim.effects}
    assert float(effs["quantization"]["step_bar"]) == pytest.approx(2.0 / 256)  # 8 bit, 2 bar
    assert float(effs["quantization"]["deadband_bar"]) == pytest.approx(0.05)
    np.testing.assert_allclose(effs["asymmetry"]["gain"], np.array(fs.MAX_BEND_DEG) / 92.3,
                               atol=1e-4)
    e = gym.make(ID, effects={"quantization": {"deadband_bar": 0.02}}).unwrapped.sim.effects[0]
    assert float(e["deadband_bar"]) == 0.02 and float(e["step_bar"]) == pytest.approx(2 / 256)
    names = {e.name for e in gym.make(ID, effects="all").unwrapped.sim.effects}
    assert "crosstalk" not in names and set(fs.EFFECT_DEFAULTS) <= names


def test_dynamic_step_with_settle_time_matches_quasistatic():
    a = np.array([0.3, 0.1, 0.0], np.float32)
    out = {}
    for mode in ("quasistatic", "dynamic"):
        env = gym.make(ID, step_mode=mode, control_period=2.0, noise=False,
                       effects=["stiffening", "asymmetry"]).unwrapped
        env.reset(seed=0)
        out[mode] = env.step(a)[0][:3]
    workspace = 0.02  # m, tip travel of a 90 deg bend
    assert np.linalg.norm(out["dynamic"] - out["quasistatic"]) < 0.005 * workspace


def test_model_file_round_trip_keeps_the_132_deg_chambers(tmp_path):
    from softenvs.modelfile import save_model
    from softenvs.effects import REGISTRY
    from softenvs.sim.simulator import Measurement

    robot = fs.fiber_spa_robot().replace_segment(0, EI=6e-5)
    eff = [REGISTRY["quantization"](robot, step_bar=0.02, deadband_bar=0.03)]
    path = save_model(tmp_path / "m.yaml", ID, robot, Measurement(), eff)
    env = gym.make(ID, model=str(path), effects=["stiffening"]).unwrapped
    assert env.robot.segments[0].EI == 6e-5
    assert env.robot.segments[0].chamber_offsets == fs.fiber_spa_robot().segments[0].chamber_offsets
    effs = {e.name: e for e in env.sim.effects}
    assert float(effs["quantization"]["step_bar"]) == 0.02  # the file's value, not the seed's
    st = effs["stiffening"]  # the seed's Table 2 curve, not a file value
    assert float(st["preload_bar"]) == 0.05 and st["shape_rel"][0] == pytest.approx(4.43, abs=0.01)


def test_committed_xml_is_the_builders_output_and_runs():
    assert (XML / "robot.xml").read_text() == export.robot_xml(), (
        "models_xml/fiber_spa is stale: run python -m softenvs.robots.fiber_spa.export")
    assert (XML / "scene.xml").read_text() == export.SCENE
    m = mujoco.MjModel.from_xml_path(str(XML / "scene.xml"))
    assert m.camera("side").id >= 0 and m.nu == 3
    np.testing.assert_allclose(m.actuator_ctrlrange, [[0, 0.4]] * 3)


def test_synth_follows_the_seed_protocol_and_is_deterministic():
    U = sweep_protocol(150)
    assert U.shape == (150, 3) and U.min() == pytest.approx(0.05) and U.max() == pytest.approx(0.4)
    # the first block sweeps chamber 1 up then down with the others at the preload
    top = np.argmax(U[:, 0])
    assert np.all(np.diff(U[:top + 1, 0]) > 0) and np.all(U[:top + 1, 1:] == 0.05)
    a, b, c = synth(60, 0), synth(60, 0), synth(60, 1)
    np.testing.assert_array_equal(a.pos["distal_tip"], b.pos["distal_tip"])
    assert not np.allclose(a.pos["distal_tip"], c.pos["distal_tip"])
    assert a.meta["env"] == ID and a.meta["units"]["positions"] == "mm"
    assert len(a.meta["tip_theta_deg"]) == len(a) == 10 + 4 * 60
    assert max(a.meta["tip_theta_deg"]) > 80.0  # the sweep reaches the ~90 deg maximum
    q = synth(60, 0, effects=["quantization"])
    assert q.meta["effects"]["quantization"]["step_bar"] == pytest.approx(2 / 256)
    with pytest.raises(ValueError):
        synth(0, 0)


def test_cli_synth_and_calibrate_work_for_the_module(tmp_path, capsys):
    from softenvs.cli import main

    log = tmp_path / "log.csv"
    assert main(["synth", "--env", ID, "--effects", "asymmetry", "--commands", "25", "--seed",
                 "0", "--out", str(log)]) in (0, None)
    assert main(["calibrate", str(log), "--env", ID, "--effects", "none", "--out",
                 str(tmp_path / "m.yaml")]) in (0, None)
    env = gym.make(ID, model=str(tmp_path / "m.yaml")).unwrapped
    assert env.robot.name == "fiber_spa"
