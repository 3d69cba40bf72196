"""PaulSegment-v0: spaces, reward and info, configuration errors, the committed MJCF, dynamic
stepping against the quasi-static step, and the log synthesiser (the generic contract of every
env: tests/test_env_contract.py)."""

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import softenvs  # noqa: F401  (registers the envs)
from softenvs.effects import registry_for
from softenvs.robots.paul_segment import export
from softenvs.robots.paul_segment.env import PaulSegmentEnv
from softenvs.robots.paul_segment.synth import synth

ID = "PaulSegment-v0"
ROOT = Path(__file__).resolve().parents[2] / "models_xml" / "paul_segment"


def test_spaces():
    env = gym.make(ID)
    assert env.unwrapped.model.nu == 3 and env.action_space.shape == (3,)
    assert env.observation_space.shape == (9,)


def test_reward_and_info():
    env = gym.make(ID, noise=False)
    obs, info = env.reset(seed=0)
    np.testing.assert_allclose(info["applied_pressure_bar"], 0.0)
    obs, r, term, trunc, info = env.step(np.array([400, 0, 0], np.float32))
    assert r == pytest.approx(-np.linalg.norm(obs[3:6] - obs[6:9]))
    np.testing.assert_allclose(info["inflation_state_ms"], [400, 0, 0], atol=0.5)
    np.testing.assert_allclose(info["commanded_valve_time_ms"], [400, 0, 0])
    np.testing.assert_allclose(info["tip_true_m"], obs[3:6])  # noise=False


def test_clipped_valve_times_and_bad_arguments():
    env = gym.make(ID).unwrapped
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="clipped"):
        *_, info = env.step(np.array([5000.0, -5000.0, 0.0]))
    np.testing.assert_allclose(info["commanded_valve_time_ms"], [1000, -1000, 0])
    with pytest.raises(ValueError, match="settle_time"):
        PaulSegmentEnv(settle_time=0.5)
    with pytest.raises(ValueError, match="n_links"):
        PaulSegmentEnv(n_links=1)


def test_effect_configuration_forms():
    names = {e.name for e in PaulSegmentEnv(effects="all").sim.effects}
    assert names == set(registry_for("paul")) == {"payload", "crosstalk", "sensor_nonlinearity"}
    e = PaulSegmentEnv(effects={"payload": {"segments": 2}}).sim
    assert e.opts.extra_segments == 2
    assert e.model.body_mass.sum() == pytest.approx(3 * 0.187)
    with pytest.raises(ValueError, match="unknown effect"):
        PaulSegmentEnv(effects=["backlash"])
    with pytest.raises(ValueError, match="not available"):
        PaulSegmentEnv(effects=["creep"])  # a flagship effect, not modelled for PAUL
    with pytest.raises(ValueError, match="integer"):
        PaulSegmentEnv(effects={"payload": {"segments": 1.5}})
    with pytest.raises(ValueError, match="outside"):
        PaulSegmentEnv(effects={"payload": {"segments": 3}})
    with pytest.raises(ValueError, match="no parameter"):
        PaulSegmentEnv(effects={"crosstalk": {"gian": 0.1}})


def test_committed_xml_is_the_builders_output():
    assert (ROOT / "robot.xml").read_text() == export.robot_xml(), (
        "models_xml/paul_segment is stale: run python -m softenvs.robots.paul_segment.export")
    assert (ROOT / "scene.xml").read_text() == export.SCENE
    for f in ("README.md", "LICENSE"):
        assert (ROOT / f).is_file()


@pytest.mark.parametrize("effects,tip_tol_m,volt_tol", [
    (None, 1e-6, 1e-4),
    # a hanging payload segment swings longer, and the cords' hysteresis sees the swing's path
    ("all", 5e-4, 0.15),
])
def test_dynamic_step_of_settle_time_matches_quasistatic(effects, tip_tol_m, volt_tol):
    qs = PaulSegmentEnv(effects=effects, noise=False)
    dy = PaulSegmentEnv(effects=effects, noise=False, step_mode="dynamic", control_period=2.0)
    qs.reset(seed=1)
    dy.reset(seed=1)
    for a in ([700, 300, 0], [-1000, -400, 600], [200, 900, -1000]):
        oq = qs.step(np.array(a, float))[0]
        od = dy.step(np.array(a, float))[0]
        assert np.abs(oq[3:6] - od[3:6]).max() < tip_tol_m
        assert np.abs(oq[:3] - od[:3]).max() < volt_tol
    assert np.abs(oq[3:5]).max() > 0.01  # the commands bent the segment (> 10 mm)


def test_synth_is_deterministic_and_follows_the_protocol(tmp_path):
    a = synth(6, seed=5, effects=["sensor_nonlinearity"])
    b = synth(6, seed=5, effects=["sensor_nonlinearity"])
    c = synth(6, seed=6, effects=["sensor_nonlinearity"])
    np.testing.assert_array_equal(a.pos["tip"], b.pos["tip"])
    np.testing.assert_array_equal(a.volts, b.volts)
    assert not np.allclose(a.u, c.u)
    assert a.u.shape == (12, 3) and a.volts.shape == (12, 3)
    np.testing.assert_array_equal(a.u[0::2], -1000.0)  # full deflation before every point
    inf = a.u[1::2]
    assert np.all((inf >= 0) & (inf <= 1000) & (inf % 50 == 0))
    assert len({tuple(r) for r in inf}) == len(inf)  # never repeated
    np.testing.assert_allclose(np.diff(a.t), 2.5)
    # deflated rows: the segment hangs at rest, 100 mm below the base (within camera noise)
    assert np.abs(a.pos["tip"][0::2, :2]).max() < 3.0
    assert a.meta["env"] == ID and a.meta["units"]["u"].startswith("ms")
    path = a.save(tmp_path / "paul.csv")
    header = path.read_text().splitlines()[0].split(",")
    assert header[:4] == ["t_s", "u1", "u2", "u3"] and header[-1] == "v3_V"
    with pytest.raises(ValueError):
        synth(0, seed=0)
