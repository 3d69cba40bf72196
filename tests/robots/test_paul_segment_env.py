"""PaulSegment-v0: the Gymnasium contract, determinism, configuration errors, the committed MJCF,
dynamic stepping against the quasi-static step, and the log synthesiser."""

import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import softenvs  # noqa: F401  (registers the envs)
from softenvs.effects import registry_for
from softenvs.robots.paul_segment import export
from softenvs.robots.paul_segment.env import PaulSegmentEnv
from softenvs.robots.paul_segment.synth import synth

ID = "PaulSegment-v0"
ROOT = Path(__file__).resolve().parents[2] / "models_xml" / "paul_segment"


@pytest.mark.parametrize("mode", ["quasistatic", "dynamic"])
def test_gymnasium_and_sb3_check_env(mode):
    from stable_baselines3.common.env_checker import check_env as sb3_check

    env = gym.make(ID, step_mode=mode, effects="all")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped, skip_render_check=True)
        sb3_check(env.unwrapped, warn=False)
    assert env.unwrapped.model.nu == 3 and env.action_space.shape == (3,)
    assert env.observation_space.shape == (9,)


def _rollout(seed, n=4, **kw):
    env = gym.make(ID, effects="all", **kw)
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [obs]
    for _ in range(n):
        obs, *_ = env.step(env.action_space.sample())
        out.append(obs)
    return np.array(out)


def test_seed_fixes_trajectory_and_different_seed_differs():
    a, b, c = _rollout(3), _rollout(3), _rollout(4)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert np.all(np.isfinite(a))


def test_reward_info_and_time_limit():
    env = gym.make(ID, noise=False)
    obs, info = env.reset(seed=0)
    np.testing.assert_allclose(info["applied_pressure_bar"], 0.0)
    obs, r, term, trunc, info = env.step(np.array([400, 0, 0], np.float32))
    assert r == pytest.approx(-np.linalg.norm(obs[3:6] - obs[6:9]))
    assert info["reward_distance"] == r and not term
    np.testing.assert_allclose(info["inflation_state_ms"], [400, 0, 0], atol=0.5)
    np.testing.assert_allclose(info["commanded_valve_time_ms"], [400, 0, 0])
    assert info["time_s"] == pytest.approx(2.0)
    for _ in range(49):
        *_, trunc, _ = env.step(np.zeros(3, np.float32))
    assert trunc


def test_bad_actions_and_arguments():
    env = gym.make(ID).unwrapped
    env.reset(seed=0)
    for bad in ([np.nan] * 3, [np.inf, 0, 0], [10.0] * 2, [[1, 2, 3]] * 2):
        with pytest.raises(ValueError):
            env.step(np.array(bad))
    with pytest.warns(UserWarning, match="clipped"):
        obs, *_, info = env.step(np.array([5000.0, -5000.0, 0.0]))
    assert np.all(np.isfinite(obs))
    np.testing.assert_allclose(info["commanded_valve_time_ms"], [1000, -1000, 0])
    strict = gym.make(ID, invalid_action="raise").unwrapped
    strict.reset(seed=0)
    with pytest.raises(ValueError, match="ms"):
        strict.step(np.array([1200.0, 0, 0]))
    with pytest.raises(ValueError, match="settle_time"):
        PaulSegmentEnv(settle_time=0.5)
    with pytest.raises(ValueError, match="step_mode"):
        PaulSegmentEnv(step_mode="fast")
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


def test_make_vec():
    envs = gym.make_vec(ID, num_envs=2, vectorization_mode="sync")
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2, 9)
    obs, r, *_ = envs.step(envs.action_space.sample())
    assert r.shape == (2,) and np.all(np.isfinite(obs))
    envs.close()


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


def _gl_available():
    try:
        import mujoco

        r = mujoco.Renderer(mujoco.MjModel.from_xml_string("<mujoco/>"), 8, 8)
        r.close()
        return True
    except Exception:
        return False


@pytest.mark.skipif(not _gl_available(), reason="no OpenGL (EGL/OSMesa) on this machine")
def test_render_rgb_array_from_the_side_camera():
    env = gym.make(ID, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.array([1000.0, 0, 0], np.float32))
    img = env.render()
    assert img.shape == (360, 480, 3) and img.dtype == np.uint8
    assert img.std() > 5  # something is drawn
    env.close()
