"""Canonical logs <-> Minari datasets (softenvs.minari_io), stored under a temporary directory."""

import math

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("minari")

import minari  # noqa: E402

import softenvs  # noqa: E402,F401  (registers the envs)
from softenvs.agents.seed000.bench import make_sim  # noqa: E402
from softenvs.cli import main  # noqa: E402
from softenvs.minari_io import MinariIOError, export_log, read_log  # noqa: E402
from softenvs.replay import synth  # noqa: E402

ENV = "SoftPneumatic2Seg-v0"
N_CMD, PER_EP = 20, 8


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    root = tmp_path_factory.mktemp("minari")
    log = synth(make_sim(2, {"crosstalk": {}}), ENV, N_CMD, seed=3)
    ds = export_log(log, "softenvs/synth-v0", root=root, commands_per_episode=PER_EP)
    return log, ds, root


def test_round_trip_preserves_the_log_exactly(exported):
    log, ds, root = exported
    back = read_log("softenvs/synth-v0", root=root)
    np.testing.assert_array_equal(back.t, log.t)  # s
    np.testing.assert_array_equal(back.u, log.u)  # bar
    assert back.roles == log.roles
    for r in log.roles:
        np.testing.assert_array_equal(back.pos[r], log.pos[r])  # mm
    assert back.meta == log.meta
    by_path = read_log(str(root / "softenvs" / "synth-v0"))  # the dataset's directory
    np.testing.assert_array_equal(by_path.pos["distal_tip"], log.pos["distal_tip"])
    assert ds.total_episodes == math.ceil(log.command_index()[-1] / PER_EP + 1e-9)
    assert ds.total_steps == len(log)


def test_dataset_follows_the_env_spaces_and_minari_loads_it(exported, monkeypatch):
    log, _, root = exported
    env = gym.make(ENV)
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(root))
    ds = minari.load_dataset("softenvs/synth-v0")  # minari's own loader, no download
    assert ds.observation_space == env.observation_space
    assert ds.action_space == env.action_space
    assert ds.recover_environment().observation_space == env.observation_space
    P, rows = log.positions(), 0
    for ep in ds.iterate_episodes():
        T = len(ep.actions)
        assert ep.observations.shape == (T + 1, 17)
        assert all(env.observation_space.contains(o) for o in ep.observations)
        assert all(env.action_space.contains(a) for a in ep.actions)
        # observations: positions in m (the env's unit) of the next sample, goal = the
        # settled distal position of the command; reward = the env's -|distal - goal| (m)
        obs = ep.observations[1:]
        np.testing.assert_allclose(obs[:, [0, 1, 2, 7, 8, 9]].reshape(T, 2, 3) * 1e3,
                                   P[rows:rows + T], rtol=0, atol=1e-9)
        np.testing.assert_allclose(ep.rewards, -np.linalg.norm(obs[:, 7:10] - obs[:, 14:17],
                                                               axis=1), atol=1e-15)
        np.testing.assert_array_equal(ep.actions, log.u[rows:rows + T].astype(np.float32))
        assert not ep.terminations.any() and ep.truncations[-1] and not ep.truncations[:-1].any()
        rows += T
    assert rows == len(log)
    # at the end of every hold the tip is at its goal: the reward there is 0
    assert np.isclose(max(ep.rewards), 0.0)


def test_bad_dataset_id_or_path_gives_one_clear_error(exported, tmp_path):
    log, _, root = exported
    with pytest.raises(MinariIOError, match="no Minari dataset 'softenvs/missing-v0' at"):
        read_log("softenvs/missing-v0", root=root)
    with pytest.raises(MinariIOError, match="no Minari dataset"):
        read_log(str(tmp_path / "nowhere"))
    with pytest.raises(MinariIOError, match="already exists"):
        export_log(log, "softenvs/synth-v0", root=root)
    with pytest.raises(MinariIOError, match=r"observes \(10,\), not the \(7 x 2 tips"):
        export_log(log, "softenvs/other-v0", env_id="SoftPneumatic1Seg-v0", root=root)


def test_cli_export_minari(exported, tmp_path, capsys):
    log, _, _ = exported
    path = log.save(tmp_path / "log.csv")
    args = ["export-minari", str(path), "--env", ENV, "--root", str(tmp_path / "ds")]
    assert main(args + ["--dataset-id", "softenvs/cli-v0"]) == 0
    np.testing.assert_allclose(read_log("softenvs/cli-v0", root=tmp_path / "ds").u, log.u,
                               atol=5e-7)  # the CSV keeps 6 decimals
    assert main(args + ["--dataset-id", "softenvs/cli-v0"]) == 2  # exists: one line, exit 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "already exists" in err[0]


def test_env_rollouts_replay_exactly(tmp_path):
    from softenvs.minari_io import export_rollouts

    env_id = "SoftPneumatic1Seg-v0"
    ds = export_rollouts(env_id, "softenvs/rollout-v0", 2, root=tmp_path, seed=5,
                         max_episode_steps=3)
    env = gym.make(env_id, max_episode_steps=3)
    assert ds.observation_space == env.observation_space and ds.action_space == env.action_space
    for ep in ds.iterate_episodes():
        assert len(ep.actions) == 3 and ep.truncations[-1] and not ep.terminations.any()
        obs, _ = env.reset(seed=5 + int(ep.id))  # the recorded seed reproduces it
        np.testing.assert_array_equal(ep.observations[0], obs)
        for k, a in enumerate(ep.actions):
            obs, r, *_ = env.step(a)
            np.testing.assert_array_equal(ep.observations[k + 1], obs)
            assert ep.rewards[k] == r
        np.testing.assert_allclose(ep.infos["commanded_pressure_bar"][1:], ep.actions,
                                   atol=1e-7)
