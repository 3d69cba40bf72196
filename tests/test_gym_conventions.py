"""Gymnasium conventions of every env (issue #14 item 7): ``action_space="normalized"`` maps
Box(-1, 1) affinely onto the native bounds (the rig's limits on hardware); observations stay in
their finite, physics-derived bounds under random rollouts; ``observation="goal"`` gives the
Dict of Gymnasium-Robotics with a batched ``compute_reward`` equal to the step reward; the
episode length is stated."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import softenvs  # noqa: F401  (registers the envs)
from softenvs.envs.base import REACH_MARGIN
from softenvs.registration import ENVS

IDS = list(ENVS)
#: observation indices that are positions (m) in the flat vector, goal included
POS = {"SoftPneumatic2Seg-v0": [0, 1, 2, 7, 8, 9, 14, 15, 16],
       "SoftPneumatic1Seg-v0": [0, 1, 2, 7, 8, 9], "PaulSegment-v0": [3, 4, 5, 6, 7, 8],
       "FiberSPA-v0": [0, 1, 2], "TrunkArm-v0": [0, 1, 2, 7, 8, 9, 14, 15, 16, 33, 34, 35],
       "ScissorDTPM-v0": [0, 1, 5, 6]}


def _make(env_id, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id, **kw)


@pytest.mark.parametrize("env_id", IDS)
def test_normalized_action_maps_onto_native_bounds(env_id):
    nat = _make(env_id, noise=False)
    env = _make(env_id, noise=False, action_space="normalized")
    u = env.unwrapped
    sp = env.action_space
    assert sp.dtype == np.float32 and np.all(sp.low == -1) and np.all(sp.high == 1)
    box = u.native_action_space
    assert box.shape == sp.shape and box == nat.action_space
    lo, hi = box.low.astype(float), box.high.astype(float)
    env.reset(seed=3)
    nat.reset(seed=3)
    rng = np.random.default_rng(0)
    for a in (-np.ones(sp.shape), np.ones(sp.shape), np.zeros(sp.shape),
              rng.uniform(-1, 1, sp.shape)):
        a = a.astype(np.float32)
        obs, r, *_, info = env.step(a)
        native = lo + (a.astype(float) + 1.0) * (hi - lo) / 2
        np.testing.assert_allclose(u.sim.commanded, native, rtol=0, atol=1e-9 * (hi - lo).max())
        assert np.all(u.sim.commanded >= lo) and np.all(u.sim.commanded <= hi)
        obs_n, r_n, *_ = nat.step(native)  # the same command in native units, same state
        np.testing.assert_allclose(obs, obs_n, rtol=0, atol=1e-9)
        assert r == pytest.approx(r_n, abs=1e-12)
    # invalid_action acts in normalized units: 2 is clipped to 1 (warned), or raises
    with pytest.warns(UserWarning, match=r"\(normalized\)"):
        env.step(np.full(sp.shape, 2.0))
    np.testing.assert_allclose(u.sim.commanded, hi, rtol=0, atol=1e-9 * (hi - lo).max())
    strict = _make(env_id, action_space="normalized", invalid_action="raise")
    strict.reset(seed=0)
    with pytest.raises(ValueError, match=r"outside \[-1, 1\] \(normalized\)"):
        strict.step(np.full(sp.shape, 1.5))
    for e in (env, nat, strict):
        e.close()


def test_normalized_on_hardware_uses_the_rig_limits(tmp_path):
    """Per-channel rig limits narrower than the simulator's 0-1.8 bar: +-1 is exactly them."""
    from hw.hw_helpers import rig_doc, write_yaml
    from softenvs.hw.emulate import EmulatedRig

    lo, hi = [0.0, 0.1, 0.05], [1.6, 1.2, 1.0]
    src = write_yaml(tmp_path / "rig.yaml", rig_doc(1, regulator={"min_bar": lo, "max_bar": hi}))
    emu = EmulatedRig(src).start()
    try:
        rig = emu.write_rig(tmp_path / "rig-emulated.yaml")
        env = _make("SoftPneumatic1Seg-v0", backend="hardware", rig=str(rig), settle_time=0.05,
                    action_space="normalized", invalid_action="raise")
        try:
            assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
            env.reset(seed=0)
            for a, want in ((np.ones(3), hi), (-np.ones(3), lo),
                            (np.zeros(3), (np.add(lo, hi)) / 2)):
                with warnings.catch_warnings():
                    warnings.simplefilter("error", UserWarning)  # no clamp anywhere
                    *_, info = env.step(a.astype(np.float32))
                sent = np.asarray(env.unwrapped.sim.commanded, float)
                np.testing.assert_allclose(sent, want, rtol=0, atol=1e-12)
                assert np.all(sent <= np.asarray(hi)) and np.all(sent >= np.asarray(lo))
                np.testing.assert_allclose(info["commanded_pressure_bar"], want, atol=1e-12)
        finally:
            env.close()
    finally:
        emu.stop()


@pytest.mark.parametrize("env_id", IDS)
def test_observation_bounds_are_finite_from_the_spec(env_id):
    env = _make(env_id)
    u = env.unwrapped
    sp = env.observation_space
    assert np.all(np.isfinite(sp.low)) and np.all(np.isfinite(sp.high))
    b = REACH_MARGIN * u.reach_m()
    width = sp.high[POS[env_id]] - sp.low[POS[env_id]]
    np.testing.assert_allclose(width, 2 * b)  # positions: +- margin x reach per axis
    env.close()


@pytest.mark.parametrize("mode", ["quasistatic", "dynamic"])
@pytest.mark.parametrize("env_id", IDS)
def test_random_rollouts_stay_inside_observation_space(env_id, mode):
    """All effects, seeded, extremes and random commands: every observation is contained."""
    env = _make(env_id, step_mode=mode, effects="all")
    sp = env.observation_space
    reach = env.unwrapped.reach_m()
    far = 0.0
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed)
        assert sp.contains(obs), obs
        env.action_space.seed(seed)
        n = 16 if mode == "dynamic" else 24
        for k in range(n):
            a = (env.action_space.high if k % 4 == 1 else env.action_space.low if k % 4 == 3
                 else env.action_space.sample())
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                obs, *_ = env.step(a)
            assert sp.contains(obs), (k, obs, sp)
            c = (sp.high + sp.low)[POS[env_id]] / 2
            far = max(far, np.abs(obs[POS[env_id]] - c).max() / reach)
    assert far > 0.3  # the rollout went somewhere: the bounds were exercised, not trivially met
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_goal_dict_and_compute_reward_equal_step_reward(env_id):
    env = _make(env_id, observation="goal", effects="all")
    u = env.unwrapped
    flat = _make(env_id, effects="all")
    sp = env.observation_space
    assert isinstance(sp, gym.spaces.Dict)
    assert set(sp.spaces) == {"observation", "achieved_goal", "desired_goal"}
    k = u.goal_dim
    fsp = flat.observation_space
    assert sp["observation"].shape == (fsp.shape[0] - k,)
    assert sp["desired_goal"].shape == sp["achieved_goal"].shape == (k,)
    obs, info = env.reset(seed=5)
    fobs, _ = flat.reset(seed=5)
    assert sp.contains(obs)
    np.testing.assert_array_equal(obs["observation"], fobs[:-k])
    np.testing.assert_array_equal(obs["desired_goal"], fobs[-k:])
    env.action_space.seed(5)
    ach, des, rew = [], [], []
    for _ in range(4):
        a = env.action_space.sample()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            obs, r, term, trunc, info = env.step(a)
            fobs, fr, *_ = flat.step(a)
        assert sp.contains(obs)
        np.testing.assert_array_equal(obs["observation"], fobs[:-k])  # same state, same noise
        assert r == fr
        assert float(u.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)) == \
            pytest.approx(r, abs=1e-12)
        ach.append(obs["achieved_goal"]), des.append(obs["desired_goal"]), rew.append(r)
    batch = u.compute_reward(np.array(ach), np.array(des), [{}] * 4)
    assert batch.shape == (4,)
    np.testing.assert_allclose(batch, rew, rtol=0, atol=1e-12)
    # relabelling with the achieved goal gives the best reward, 0
    np.testing.assert_allclose(u.compute_reward(np.array(ach), np.array(ach), None), 0, atol=1e-7)
    assert not u.compute_terminated(np.array(ach), np.array(des), None).any()
    assert u.compute_truncated(np.array(ach), np.array(des), None).shape == (4,)
    env.close()
    flat.close()


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_in_both_new_modes(env_id):
    from stable_baselines3.common.env_checker import check_env as sb3_check

    for kw in ({"action_space": "normalized"}, {"observation": "goal"},
               {"action_space": "normalized", "observation": "goal"}):
        env = _make(env_id, **kw)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            check_env(env.unwrapped, skip_render_check=True)
            if "observation" in kw:
                sb3_check(env.unwrapped, warn=False)  # its goal-env checks: batched reward
        env.close()


def test_her_sac_runs_on_the_goal_env():
    """A tiny SAC + HerReplayBuffer run on the normalized goal env (relabels via compute_reward)."""
    from stable_baselines3 import SAC, HerReplayBuffer

    env = _make("SoftPneumatic1Seg-v0", action_space="normalized", observation="goal",
                max_episode_steps=20)
    model = SAC("MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer,
                replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
                learning_starts=60, batch_size=32, buffer_size=1000, train_freq=4,
                gradient_steps=1, policy_kwargs={"net_arch": [32, 32]}, seed=0, device="cpu")
    model.learn(total_timesteps=200)
    assert model.replay_buffer.size() > 0
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(action)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_episode_length_stated_and_listed(env_id):
    from softenvs.catalog import env_info

    steps = gym.spec(env_id).max_episode_steps
    assert steps == 50
    assert env_info(env_id)["max_episode_steps"] == steps
    doc = gym.spec(env_id).entry_point
    mod, cls = doc.split(":")
    import importlib

    text = getattr(importlib.import_module(mod), cls).__doc__
    assert "Episode end" in text and (f"{steps} steps" in text or f"({steps})" in text)
    assert 'action_space="normalized"' in text and 'observation="goal"' in text


def test_flat_env_has_no_goal_api():
    """SB3's checker takes any env with compute_reward for a goal env: flat envs have none."""
    env = _make("PaulSegment-v0")
    assert not hasattr(env.unwrapped, "compute_reward")
    assert hasattr(_make("PaulSegment-v0", observation="goal").unwrapped, "compute_reward")
