"""Env API edges, for every registered env: only real numeric actions are accepted (strings,
bytes, booleans, complex and object arrays raise TypeError, a wrong shape ValueError), and a
closed env refuses ``step`` and ``reset`` with a one-line RuntimeError."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import softenvs  # noqa: F401  (registers the envs)
from softenvs.registration import ENVS

ENV_IDS = sorted(ENVS)


@pytest.fixture(scope="module")
def envs():
    made = {env_id: gym.make(env_id, noise=False) for env_id in ENV_IDS}
    yield made
    for env in made.values():
        env.close()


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


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_non_real_actions_raise_type_error_and_normal_ones_step(env_id, envs):
    env = envs[env_id]
    env.reset(seed=0)
    space = env.action_space
    n = space.shape[0]
    mid = ((space.low.astype(float) + space.high) / 2).round(1)
    for name, action in _bad_actions(n, mid).items():
        with pytest.raises(TypeError) as err:
            env.step(action)
        assert "\n" not in str(err.value) and "real numeric" in str(err.value), (env_id, name)
    with pytest.raises(ValueError):
        env.step(np.zeros(n + 1))
    obs0 = env.reset(seed=0)[0]
    for action in (mid.astype(np.float32), list(mid), mid.astype(np.float64),
                   np.rint(mid).astype(np.int64), space.sample()):
        obs, reward, term, trunc, info = env.step(action)
        assert obs.shape == obs0.shape and np.all(np.isfinite(obs)) and np.isfinite(reward)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_step_and_reset_after_close_raise(env_id):
    env = gym.make(env_id, noise=False)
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
