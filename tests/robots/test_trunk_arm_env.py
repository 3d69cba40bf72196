"""TrunkArm-v0: spaces, reward and info, the committed MJCF, effect configuration, log synthesis
(the generic contract of every env: tests/test_env_contract.py)."""

from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import softenvs  # noqa: F401  (registers the envs)
from softenvs.robots.trunk_arm import export
from softenvs.robots.trunk_arm.synth import MOTIFS, motif_commands, synth

ID = "TrunkArm-v0"
ROOT = Path(__file__).resolve().parents[2] / "models_xml" / "trunk_arm"


def test_committed_xml_is_the_builders_output():
    assert (ROOT / "robot.xml").read_text() == export.robot_xml(), (
        "models_xml/trunk_arm is stale: run python -m softenvs.robots.trunk_arm.export")
    assert (ROOT / "scene.xml").read_text() == export.SCENE
    m = mujoco.MjModel.from_xml_path(str(ROOT / "scene.xml"))
    assert m.nu == 12 and m.camera("side").id >= 0
    np.testing.assert_allclose(m.actuator_ctrlrange, [[0.0, 120.0]] * 12)
    for i in range(3):
        assert m.sensor(f"seg{i + 1}_tip_quat").type == mujoco.mjtSensor.mjSENS_FRAMEQUAT
    assert m.sensor("strip12_length").type == mujoco.mjtSensor.mjSENS_TENDONPOS


def test_spaces_and_effects():
    from softenvs.effects import registry_for

    env = gym.make(ID, effects="all")
    assert env.observation_space.shape == (36,) and env.action_space.shape == (12,)
    names = {e.name for e in env.unwrapped.sim.effects}
    assert {"sensor_nonlinearity", "dynamics"} <= names == set(registry_for("trunk"))


def test_reward_info_and_units():
    env = gym.make(ID, noise=False)
    obs, info = env.reset(seed=0)
    obs, r, term, trunc, info = env.step(np.full(12, 30.0, np.float32))
    assert r == pytest.approx(-np.linalg.norm(obs[14:17] - obs[33:36]))
    assert info["reward_distance"] == r and not term and not trunc
    assert info["configuration_m"].shape == (3, 3)
    np.testing.assert_allclose(info["commanded_pressure_kpa"], 30.0)
    V = obs[21:33]
    R = info["strip_resistance_ohm"]
    np.testing.assert_allclose(V, 9.0 * 7.5e6 / (R + 7.5e6), rtol=1e-12)  # the seed's divider


def test_bad_arguments():
    with pytest.raises(ValueError, match="not available"):
        gym.make(ID, effects=["creep"])
    with pytest.raises(ValueError, match="outside"):
        gym.make(ID, effects={"dynamics": {"damping_scale": -1.0}})
    with pytest.raises(ValueError, match="n_links"):
        gym.make(ID, n_links=0)


def test_effect_configuration_forms():
    assert gym.make(ID).unwrapped.sim.effects == []
    e = gym.make(ID, effects={"sensor_nonlinearity": {"relax_tau_s": 2.0}}).unwrapped.sim.effects
    np.testing.assert_allclose(e[0]["relax_tau_s"], [2.0] * 4)
    assert gym.make(ID, effects="dynamics").unwrapped.sim.time_stepped


def test_synth_is_deterministic_and_follows_the_protocol(tmp_path):
    a = synth(12, seed=1, effects=["sensor_nonlinearity"])
    b = synth(12, seed=1, effects=["sensor_nonlinearity"])
    c = synth(12, seed=2, effects=["sensor_nonlinearity"])
    np.testing.assert_array_equal(a.voltage, b.voltage)
    np.testing.assert_array_equal(a.positions(), b.positions())
    assert not (a.u.shape == c.u.shape and np.allclose(a.u, c.u) and np.allclose(a.voltage,
                                                                                  c.voltage))
    assert a.meta["env"] == ID and a.meta["units"]["u"] == "kPa"
    assert a.roles == ["seg1_tip", "seg2_tip", "seg3_tip"] and a.voltage.shape == (len(a), 12)
    assert np.all(np.diff(a.t) > 0) and a.u.min() >= 0 and a.u.max() <= 120
    p = a.save(tmp_path / "trunk.csv")
    header = p.read_text().splitlines()[0].split(",")
    assert header[:2] == ["t_s", "u1"] and "seg3_tip_z_mm" in header and header[-1] == "v12"
    # the seed's motifs: sweep levels, 3 s holds; steps 100 kPa for 15 s; randoms 50-120 kPa
    rng = np.random.default_rng(0)
    sw = motif_commands("sweep", rng)
    assert len(sw) == 100 and max(u[8] for u, _ in sw) == 120 and sw[1][1] == 3.0
    st = motif_commands("step", rng)
    assert st[0][1] == 15.0 and set(np.nonzero(st[0][0])[0]) == {0, 4, 8}
    ra = np.array([u for u, _ in motif_commands("random", rng)])
    assert len(ra) == 100 and np.all((ra == 0) | ((ra >= 50) & (ra <= 120)))
    ext = motif_commands("extension", rng)
    np.testing.assert_array_equal(ext[0][0][:4], 50.0)
    assert set(MOTIFS) == {"sweep", "step", "random", "swing", "extension"}
    with pytest.raises(ValueError, match="motif"):
        synth(3, 0, motif="wiggle")
