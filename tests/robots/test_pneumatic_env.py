"""SoftPneumatic2Seg-v0 / SoftPneumatic1Seg-v0: spaces, reward indices, effect configuration, model
files (the generic contract of every env: tests/test_env_contract.py)."""

import gymnasium as gym
import numpy as np
import pytest

import softenvs  # noqa: F401  (registers the envs)
from softenvs.effects import REGISTRY


@pytest.mark.parametrize("env_id,n", [("SoftPneumatic2Seg-v0", 2), ("SoftPneumatic1Seg-v0", 1)])
def test_spaces(env_id, n):
    env = gym.make(env_id)
    assert env.action_space.shape == (3 * n,) and env.action_space.high.max() == pytest.approx(1.8)
    assert env.observation_space.shape == (7 * n + 3,)


def test_reward_is_minus_the_distal_tip_distance_in_metres():
    env = gym.make("SoftPneumatic2Seg-v0", noise=False)
    env.reset(seed=0)
    obs, r, term, trunc, info = env.step(np.full(6, 0.5, np.float32))
    tip, goal = obs[7:10], obs[14:17]
    assert r == pytest.approx(-np.linalg.norm(tip - goal))
    assert info["reward_distance"] == r
    assert set(info) >= {"applied_pressure_bar", "commanded_pressure_bar"}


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
    with pytest.raises(ValueError, match=r"model: key"):  # where a regulator rig takes it
        gym.make("SoftPneumatic2Seg-v0", model=str(path), backend="hardware", rig="x.yaml")
