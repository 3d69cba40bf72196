"""The Gymnasium contract of every registered env (the ids of softenvs.registration): what
SoftRobotEnv's episode template (reset/step, the action checks, the backend= / model= checks)
guarantees whatever the robot. Robot-specific spaces, physics, effects and model files:
tests/robots/test_<robot>_env.py."""

import inspect
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import softenvs  # noqa: F401  (registers the envs)
from softenvs.envs.base import Backend
from softenvs.registration import ENVS
from softenvs.sim.measurement import Measurement

IDS = list(ENVS)


def _make(env_id, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id, **kw)


@pytest.mark.parametrize("mode", ["quasistatic", "dynamic"])
@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_and_sb3_check_env(env_id, mode):
    """Both checkers with every effect of the robot, in both step modes; the backend is a
    Backend (typing.Protocol) with the one Measurement type."""
    from stable_baselines3.common.env_checker import check_env as sb3_check

    env = _make(env_id, step_mode=mode, effects="all")
    u = env.unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(u, skip_render_check=True)
        sb3_check(u, warn=False)
    assert u.model.nu == env.action_space.shape[0] == u.sim.nu
    assert u.settle_time == 2.0 and u.control_period == 0.05
    assert u.dt == (2.0 if mode == "quasistatic" else 0.05)
    assert isinstance(u.sim, Backend) and type(u.sim.measurement) is Measurement
    assert u.sim.effects, "effects='all' configured no effect"
    env.close()


def _rollout(env_id, seed, n=3):
    env = _make(env_id, effects="all")
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [obs]
    for _ in range(n):
        out.append(env.step(env.action_space.sample())[0])
    env.close()
    return np.array(out)


@pytest.mark.parametrize("env_id", IDS)
def test_seed_fixes_trajectory_and_different_seed_differs(env_id):
    a, b, c = _rollout(env_id, 3), _rollout(env_id, 3), _rollout(env_id, 4)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert np.all(np.isfinite(a))


@pytest.mark.parametrize("env_id", IDS)
def test_reward_is_the_goal_metric_and_in_info(env_id):
    env = _make(env_id, noise=False)
    u = env.unwrapped
    obs, info0 = env.reset(seed=0)
    key = {"distance": "reward_distance", "angle": "reward_angle"}[u.goal_metric]
    assert info0["time_s"] == 0.0 and info0[key] <= 0.0
    sp = env.action_space
    mid = ((sp.low.astype(float) + sp.high) / 2).astype(sp.dtype)
    obs, r, term, trunc, info = env.step(mid)
    assert isinstance(r, float) and r <= 0.0 and not term and not trunc
    assert info[key] == r
    assert r == pytest.approx(float(u._compute_reward(u._achieved_goal(), obs[-u.goal_dim:])),
                              abs=1e-12)
    assert info["is_success"] == (-r < u.success_tolerance)
    assert set(info) == set(info0) >= {key, "is_success", "effect_states", "time_s"}
    assert info["time_s"] == pytest.approx(u.settle_time)  # one quasi-static step since reset
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_time_limit_truncates_and_episodes_never_terminate(env_id):
    assert gym.spec(env_id).max_episode_steps == ENVS[env_id].max_episode_steps
    env = _make(env_id, max_episode_steps=3)
    for episode in range(2):  # reset restarts the count
        env.reset(seed=episode)
        for i in range(3):
            *_, term, trunc, _ = env.step(env.action_space.sample())
            assert not term and trunc == (i == 2), (episode, i)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_bad_numbers_raise_and_out_of_range_is_clipped_with_one_warning(env_id):
    env = _make(env_id).unwrapped
    env.reset(seed=0)
    sp = env.action_space
    lo, hi = sp.low.astype(float), sp.high.astype(float)
    n = sp.shape[0]
    mid = (lo + hi) / 2
    for bad in (np.r_[np.nan, mid[1:]], np.r_[np.inf, mid[1:]], mid[:-1], np.r_[mid, 0.0],
                np.stack([mid, mid])):
        with pytest.raises(ValueError):
            env.step(bad)
    with pytest.warns(UserWarning, match="clipped"):
        obs, *_ = env.step(hi + (hi - lo))
    assert np.all(np.isfinite(obs))
    np.testing.assert_allclose(env.sim.commanded, hi, rtol=1e-6)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env.step(lo - (hi - lo))
    assert not [w for w in caught if "clipped" in str(w.message)]  # warned once per env
    np.testing.assert_allclose(env.sim.commanded, lo, rtol=1e-6, atol=1e-9)
    strict = _make(env_id, invalid_action="raise").unwrapped
    strict.reset(seed=0)
    with pytest.raises(ValueError, match=rf"outside .* {strict.action_unit}$"):
        strict.step(np.full(n, hi.max() + (hi - lo).max()))
    env.close()
    strict.close()


def _bad_actions(n: int, mid: np.ndarray) -> dict:
    text = [f"{x:g}" for x in mid]
    return {
        "number strings": text,
        "one string": " ".join(text),
        "str array": np.array(text),
        "bytes": np.array([t.encode() for t in text]),
        "complex": mid.astype(complex) + 1j,
        "complex, zero imaginary": mid.astype(np.complex64),
        "object array of floats": np.array(list(mid), dtype=object),
        "None": None,
        "list with None": [None] * n,
        "booleans": np.ones(n, bool),
    }


@pytest.mark.parametrize("env_id", IDS)
def test_non_real_actions_raise_type_error_and_normal_ones_step(env_id):
    """Only real numeric actions: strings, bytes, booleans, complex and object arrays raise a
    one-line TypeError; lists, float32/64 and integer arrays step."""
    env = _make(env_id, noise=False)
    env.reset(seed=0)
    space = env.action_space
    n = space.shape[0]
    mid = ((space.low.astype(float) + space.high) / 2).round(1)
    for name, action in _bad_actions(n, mid).items():
        with pytest.raises(TypeError) as err:
            env.step(action)
        assert "\n" not in str(err.value) and "real numeric" in str(err.value), (env_id, name)
    obs0 = env.reset(seed=0)[0]
    for action in (mid.astype(np.float32), list(mid), mid.astype(np.float64),
                   np.rint(mid).astype(np.int64), space.sample()):
        obs, reward, term, trunc, info = env.step(action)
        assert obs.shape == obs0.shape and np.all(np.isfinite(obs)) and np.isfinite(reward)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_step_and_reset_after_close_raise(env_id):
    env = _make(env_id, noise=False)
    env.reset(seed=0)
    a = env.action_space.sample()
    env.step(a)
    env.close()
    for call in (lambda: env.step(a), lambda: env.reset(seed=1), lambda: env.unwrapped.step(a)):
        with pytest.raises(RuntimeError) as err:
            call()
        msg = str(err.value)
        assert "\n" not in msg and "closed" in msg, msg
    env.close()  # closing twice stays harmless


@pytest.mark.parametrize("env_id", IDS)
def test_bad_convention_arguments_raise(env_id):
    entry = ENVS[env_id]
    for kw, words in (({"step_mode": "fast"}, "step_mode"),
                      ({"render_mode": "ansi"}, "render_mode"),
                      ({"invalid_action": "ignore"}, "invalid_action"),
                      ({"action_space": "unit"}, "action_space"),
                      ({"observation": "dict"}, "observation"),
                      ({"settle_time": 0.0}, "settle_time"),
                      ({"control_period": -1.0}, "control_period"), ({"bogus": 1}, "bogus")):
        with pytest.raises((ValueError, TypeError), match=words):
            entry.env_class()(**entry.kwargs, **kw)


#: the ids whose env takes backend= (FiberSPA-v0 has no hardware path of its own)
HW_IDS = [e for e in IDS if "backend" in inspect.signature(ENVS[e].env_class()).parameters]


@pytest.mark.parametrize("env_id", HW_IDS)
def test_backend_and_model_arguments_are_checked_alike(env_id):
    with pytest.raises(ValueError, match="backend must be 'sim' or 'hardware'"):
        gym.make(env_id, backend="serial")
    with pytest.raises(ValueError, match="needs rig=FILE"):
        gym.make(env_id, backend="hardware")
    with pytest.raises(ValueError, match="effects= configure the simulator"):
        gym.make(env_id, backend="hardware", rig="x.yaml", effects=["payload"])
    with pytest.raises(ValueError, match="model= configures the simulator"):
        gym.make(env_id, backend="hardware", rig="x.yaml", model="m.yaml")
    robot = _make(env_id).unwrapped.robot
    with pytest.raises(ValueError, match="pass model= or robot=, not both"):
        gym.make(env_id, model="m.yaml", robot=robot)


@pytest.mark.parametrize("env_id", IDS)
def test_make_vec(env_id):
    envs = gym.make_vec(env_id, num_envs=2, vectorization_mode="sync")
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2, *envs.single_observation_space.shape)
    obs, r, term, trunc, _ = envs.step(envs.action_space.sample())
    assert r.shape == (2,) and np.all(np.isfinite(obs)) and not term.any()
    envs.close()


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
@pytest.mark.parametrize("env_id", IDS)
def test_render_rgb_array_from_the_side_camera(env_id):
    env = _make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (360, 480, 3) and img.dtype == np.uint8
    assert img.std() > 5  # something is drawn
    env.close()
    assert _make(env_id).unwrapped.render() is None  # no render_mode: nothing


def test_a_robot_env_without_its_hooks_cannot_be_made():
    """_get_obs, _reward and _sample_goal are abstract: an env class lacking one fails at
    construction, naming it, not at its first step."""
    from softenvs.envs.base import SoftRobotEnv

    class NoHooks(SoftRobotEnv):
        def _get_obs(self):
            return np.zeros(1)

    with pytest.raises(TypeError, match="_reward"):
        NoHooks(None, lambda: None)
