"""The Gymnasium contract of SoftPneumatic2Seg-v0 / SoftPneumatic1Seg-v0."""

import os
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import softenvs  # noqa: F401  (registers the envs)
from softenvs.effects import REGISTRY

IDS = ["SoftPneumatic2Seg-v0", "SoftPneumatic1Seg-v0"]


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("mode", ["quasistatic", "dynamic"])
def test_gymnasium_and_sb3_check_env(env_id, mode):
    from stable_baselines3.common.env_checker import check_env as sb3_check

    env = gym.make(env_id, step_mode=mode, effects="all")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped, skip_render_check=True)
        sb3_check(env.unwrapped, warn=False)
    assert env.unwrapped.model.nu == env.action_space.shape[0]
    assert env.unwrapped.settle_time == 2.0


def _rollout(seed, env_id="SoftPneumatic2Seg-v0", n=5):
    env = gym.make(env_id, effects="all")
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [obs]
    for _ in range(n):
        obs, *_ = env.step(env.action_space.sample())
        out.append(obs)
    return np.array(out)


def test_seed_fixes_trajectory_and_different_seed_differs():
    a, b, c = _rollout(7), _rollout(7), _rollout(8)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_reward_is_minus_distance_in_metres_and_in_info():
    env = gym.make("SoftPneumatic2Seg-v0", noise=False)
    obs, _ = env.reset(seed=0)
    obs, r, term, trunc, info = env.step(np.full(6, 0.5, np.float32))
    tip, goal = obs[7:10], obs[14:17]
    assert r == pytest.approx(-np.linalg.norm(tip - goal))
    assert info["reward_distance"] == r
    assert set(info) >= {"applied_pressure_bar", "effect_states", "is_success"}


def test_time_limit_truncates():
    env = gym.make("SoftPneumatic1Seg-v0")
    env.reset(seed=0)
    trunc = False
    for i in range(50):
        *_, term, trunc, _ = env.step(env.action_space.sample())
        assert not term
    assert trunc


def test_bad_actions():
    env = gym.make("SoftPneumatic2Seg-v0").unwrapped
    env.reset(seed=0)
    for bad in ([np.nan] * 6, [np.inf] * 6, [0.1] * 5):
        with pytest.raises(ValueError):
            env.step(np.array(bad))
    with pytest.warns(UserWarning, match="clipped"):
        obs, *_ , info = env.step(np.full(6, 5.0))
    assert np.all(np.isfinite(obs))
    np.testing.assert_allclose(info["commanded_pressure_bar"], 1.8, rtol=1e-6)
    strict = gym.make("SoftPneumatic2Seg-v0", invalid_action="raise").unwrapped
    strict.reset(seed=0)
    with pytest.raises(ValueError):
        strict.step(np.full(6, -0.5))


def test_effect_configuration_forms():
    base = dict(id="SoftPneumatic2Seg-v0")
    assert [e.name for e in gym.make(**base).unwrapped.sim.effects] == []
    names = {e.name for e in gym.make(**base, effects="all").unwrapped.sim.effects}
    assert names == set(REGISTRY)
    e = gym.make(**base, effects={"creep": {"tau_s": 1.5}}).unwrapped.sim.effects
    assert e[0].name == "creep" and float(e[0]["tau_s"]) == 1.5
    with pytest.raises(ValueError, match="unknown effect"):
        gym.make(**base, effects=["backlash"])
    with pytest.raises(ValueError, match="outside"):
        gym.make(**base, effects={"creep": {"tau_s": -1}})
    with pytest.raises(ValueError, match="two segments"):
        gym.make("SoftPneumatic1Seg-v0", effects=["crosstalk"])


def test_effect_states_evolve_across_steps():
    env = gym.make("SoftPneumatic2Seg-v0", effects={"creep": {"tau_s": 5.0}}, noise=False)
    env.reset(seed=0)
    a = np.array([1.5, 0, 0, 0, 0, 0], np.float32)
    tips = [env.step(a)[0][7] for _ in range(3)]
    assert tips[0] > tips[1] > tips[2]  # still creeping away from chamber 1 step after step


def test_make_vec():
    envs = gym.make_vec("SoftPneumatic2Seg-v0", num_envs=2, vectorization_mode="sync")
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2, 17)
    obs, r, *_ = envs.step(envs.action_space.sample())
    assert r.shape == (2,)
    envs.close()


def test_model_file_configures_the_env(tmp_path):
    from softenvs.modelfile import save_model
    from softenvs.robots.pneumatic.spec import RobotSpec
    from softenvs.sim.simulator import Measurement

    robot = RobotSpec().replace_segment(0, EI=5e-4)
    eff = [REGISTRY["creep"](robot, tau_s=1.2)]
    path = save_model(tmp_path / "m.yaml", "SoftPneumatic2Seg-v0", robot,
                      Measurement(translation_m=np.array([0.01, 0, 0])), eff)
    env = gym.make("SoftPneumatic2Seg-v0", model=str(path), noise=False).unwrapped
    assert env.robot.segments[0].EI == 5e-4
    assert float(env.sim.effects[0]["tau_s"]) == 1.2
    obs, _ = env.reset(seed=0)
    assert obs[0] > 0.009  # the mounting translation moved the measured tip
    with pytest.raises(FileNotFoundError):
        gym.make("SoftPneumatic2Seg-v0", model=str(tmp_path / "missing.yaml"))


def test_module_prefixed_make_needs_no_import():
    code = "import gymnasium as gym; e = gym.make('softenvs:SoftPneumatic2Seg-v0'); print(e.spec.id)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "SoftPneumatic2Seg-v0" in out.stdout


def _gl_available():
    try:
        import mujoco

        r = mujoco.Renderer(mujoco.MjModel.from_xml_string("<mujoco/>"), 8, 8)
        r.close()
        return True
    except Exception:
        return False


@pytest.mark.skipif(not _gl_available(), reason="no OpenGL (EGL/OSMesa) on this machine")
def test_render_rgb_array():
    env = gym.make("SoftPneumatic2Seg-v0", render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (360, 480, 3) and img.dtype == np.uint8
    assert img.std() > 5  # something is drawn
    env.close()
    assert os.environ.get("MUJOCO_GL") in (None, "egl", "osmesa", "glfw")
