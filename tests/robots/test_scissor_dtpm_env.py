"""ScissorDTPM-v0: spaces, observation, reward and info, effect configuration, dynamic against
quasi-static stepping (the generic contract of every env: tests/test_env_contract.py)."""

import gymnasium as gym
import numpy as np
import pytest

import softenvs  # noqa: F401  (registers the envs)
from softenvs.effects import registry_for

ID = "ScissorDTPM-v0"


def test_spaces():
    env = gym.make(ID)
    assert env.action_space.shape == (2,) and env.observation_space.shape == (7,)


def test_observation_reward_and_info():
    env = gym.make(ID, effects={"payload": {"mass_kg": 0.2}}, noise=False)
    obs, _ = env.reset(seed=0)
    obs, r, term, trunc, info = env.step(np.array([1400, 1400], np.float32))
    assert r == pytest.approx(-np.linalg.norm(obs[:2] - obs[5:7]))
    assert obs[4] == pytest.approx(0.2)  # the gravity sensor reads the payload (kg)
    np.testing.assert_allclose(obs[2:4], np.deg2rad(35.0), atol=1e-3)  # encoders (rad)
    assert set(info) >= {"commanded_pwm", "link_angle_rad", "analytic_platform_m",
                         "platform_true_m", "effect_states", "is_success", "time_s"}
    assert info["time_s"] == pytest.approx(2.0)  # one 2 s settle since reset
    assert not term and not trunc


def test_effect_configuration_forms():
    assert gym.make(ID).unwrapped.sim.effects == []
    names = {e.name for e in gym.make(ID, effects="all").unwrapped.sim.effects}
    assert names == set(registry_for("dtpm")) == {"clearance", "compliance", "payload",
                                                  "quantization"}
    e = gym.make(ID, effects={"compliance": {"EI_Nm2": 30.0}}).unwrapped.sim.effects
    assert e[0].name == "compliance" and float(e[0]["EI_Nm2"]) == 30.0
    with pytest.raises(ValueError, match="not available"):
        gym.make(ID, effects=["creep"])
    with pytest.raises(ValueError, match="outside"):
        gym.make(ID, effects={"payload": {"mass_kg": 1.0}})


@pytest.mark.parametrize("effects", [None, {"payload": {"mass_kg": 0.3}, "quantization": {}}],
                         ids=["nominal", "payload+quantization"])
def test_dynamic_with_control_period_equal_settle_time_matches_quasistatic(effects):
    qs = gym.make(ID, effects=effects, noise=False).unwrapped
    dy = gym.make(ID, effects=effects, noise=False, step_mode="dynamic",
                  control_period=2.0).unwrapped
    qs.reset(seed=0)
    dy.reset(seed=0)
    for pwm in ([1650, 1600], [1150, 1300]):
        a = np.array(pwm, np.float32)
        p_qs = qs.step(a)[4]["platform_true_m"]
        p_dy = dy.step(a)[4]["platform_true_m"]
        assert np.linalg.norm(p_qs - p_dy) < 1e-3  # within 1 mm over a 1.3 m workspace


def test_dynamic_and_quasistatic_agree_at_rest_with_compliance():
    """Flexible links in dynamic mode: after 3 s of time-stepping the mechanism rests where the
    static solve puts it (the flex hinges' damping and inertia do not move an equilibrium), and
    the links do bend (the sag differs from the rigid mechanism's by millimetres)."""
    for eff in ({"compliance": {}}, {"compliance": {}, "payload": {"mass_kg": 0.15}}):
        qs = gym.make(ID, effects=eff, noise=False).unwrapped
        dy = gym.make(ID, effects=eff, noise=False, step_mode="dynamic",
                      control_period=3.0).unwrapped
        rigid = gym.make(ID, effects={k: v for k, v in eff.items() if k != "compliance"},
                         noise=False).unwrapped
        for env in (qs, dy, rigid):
            env.reset(seed=0)
        for pwm in ([1400, 1400], [1200, 1500], [1550, 1300]):
            a = np.array(pwm, np.float32)
            i_qs, i_dy, i_r = qs.step(a)[4], dy.step(a)[4], rigid.step(a)[4]
            assert np.all(np.isfinite(i_dy["platform_true_m"]))
            d = np.linalg.norm(i_qs["platform_true_m"] - i_dy["platform_true_m"])
            assert d < 1e-3, (eff, pwm, d)  # within 1 mm over a 1.3 m workspace
            sag = i_r["platform_true_m"][1] - i_dy["platform_true_m"][1]
            assert sag > 2e-3, (eff, pwm, sag)
            assert np.abs(dy.unwrapped.sim.data.qvel).max() < 1e-2  # at rest


def test_dynamic_clearance_settles_on_the_loaded_face_like_the_static_solve():
    eff = {"clearance": {"friction_Nm": 0.5}, "payload": {"mass_kg": 0.3}}
    qs = gym.make(ID, effects=eff, noise=False).unwrapped
    dy = gym.make(ID, effects=eff, noise=False, step_mode="dynamic", control_period=2.0).unwrapped
    qs.reset(seed=0)
    dy.reset(seed=0)
    a = np.array([1600, 1500], np.float32)
    iq, idy = qs.step(a)[4], dy.step(a)[4]
    np.testing.assert_allclose(idy["effect_states"]["clearance"]["play_rad"],
                               iq["effect_states"]["clearance"]["play_rad"], atol=1e-3)
    assert np.linalg.norm(iq["platform_true_m"] - idy["platform_true_m"]) < 2e-3
