"""Datasets from logs: settled samples, eqs. (1)-(3), windows and the trajectory-wise split."""

import numpy as np
import pytest

from softenvs.agents.common.data import (make_windows, path_windows, settle, split_groups,
                                state_features, step_features, u_features)
from softenvs.logs import Log
from softenvs.replay import protocol_timeline
from fixtures_seed000 import log1, rng  # noqa: F401  (pytest fixtures)


def _hand_log(U, hold=6, rest=35):
    """A log whose position encodes the sample index (x = k/100 mm) and the command (y)."""
    t, u = protocol_timeline(np.asarray(U, float), hold=hold, rest=rest)
    k = np.arange(len(t), dtype=float)
    pos = np.stack([k / 100, u.sum(axis=1), np.zeros_like(k)], axis=1)
    return Log(t, u, {"distal_tip": pos}, {"source": "hand"})


def test_settled_sample_is_the_last_of_each_hold():
    U = [[1.0, 0, 0], [0, 0.5, 0], [0, 0.5, 0], [0, 0, 0], [0.2, 0.2, 0]]
    st = settle(_hand_log(U), traj_len=100)
    # rest + 5 commands, the repeated command counted twice, the single zero command kept
    assert len(st) == 6
    np.testing.assert_allclose(st.u[1:], U)
    ends = 35 + 6 * np.arange(1, 6) - 1
    np.testing.assert_allclose(st.pos["distal_tip"][1:, 0], ends / 100)
    assert st.pos["distal_tip"][0, 0] == pytest.approx(34 / 100)  # rest block's last sample
    np.testing.assert_allclose(st.rest["distal_tip"][0], np.mean(np.arange(17, 35)) / 100)
    assert np.all(st.traj == 0)


def test_trajectories_are_chunks_and_restart_at_rests(log1):
    st = settle(log1, traj_len=25)
    assert len(st) == 121  # rest + 120 commands
    ids, counts = np.unique(st.traj, return_counts=True)
    np.testing.assert_array_equal(ids, np.arange(5))
    np.testing.assert_array_equal(counts, [25, 25, 25, 25, 21])
    two = settle([log1, log1], traj_len=50)  # a second log starts a new trajectory
    assert len(np.unique(two.traj)) == 6 and two.traj[121] == 3
    assert np.all(np.diff(two.traj) >= 0)
    with pytest.raises(ValueError, match="rest"):
        settle(log1.subset(np.arange(len(log1)) >= 40))


def test_eq1_eq2_features():
    xy = np.array([[1.0, 1.0], [0.0, -2.0], [-3.0, 0.0]])
    X = state_features(xy)
    np.testing.assert_allclose(X[0], [1, 1, np.sqrt(0.5), np.sqrt(0.5)])
    np.testing.assert_allclose(X[1], [0, -2, 0, -1], atol=1e-12)
    np.testing.assert_allclose(X[2], [-3, 0, -1, 0], atol=1e-12)
    U = u_features(X)
    np.testing.assert_allclose(U[0], np.r_[X[0], X[1] - X[0]])
    two = step_features(np.stack([xy, -xy], axis=1), "U")  # [U_1,k, U_2,k]
    assert two.shape == (2, 16)
    np.testing.assert_allclose(two[:, :8], U)


@pytest.mark.parametrize("kind,lag", [("X", 0), ("U", 1)])
@pytest.mark.parametrize("m", [0, 1, 3])
def test_windows_never_cross_a_trajectory(kind, lag, m, rng):
    traj = np.repeat([0, 1, 2, 3], [7, 3, 12, 5])
    K = len(traj)
    states = np.stack([np.arange(K, dtype=float) + 1, traj.astype(float) + 0.5], axis=1)
    W, Y, G, idx = make_windows(states, np.arange(K)[:, None], traj, m, kind)
    lens = np.bincount(traj)
    assert len(W) == np.sum(np.maximum(lens - m - lag, 0))
    for w, y, g, k in zip(W, Y, G, idx):
        assert y[0] == k and traj[k] == g
        first = k - m - lag
        assert first >= 0 and traj[first] == g  # the oldest state used is in the same run
        xs = w[:, 0] - 1 if kind == "X" else w[:, 0] + w[:, 4] - 1  # x_k of each step
        np.testing.assert_allclose(xs, np.arange(k - m, k + 1))
        assert np.all(np.abs(w[:, 1] - (g + 0.5)) < 1e-12)
    tr, va = split_groups(G, 0.25, rng)
    assert not set(G[tr]) & set(G[va])
    used_tr = {j for k in idx[tr] for j in range(k - m - lag, k + 1)}
    used_va = {j for k in idx[va] for j in range(k - m - lag, k + 1)}
    assert not used_tr & used_va  # no state is shared across the split


def test_split_is_trajectory_wise_90_10(rng):
    groups = np.repeat(np.arange(20), 10)
    tr, va = split_groups(groups, 0.1, rng)
    assert len(np.unique(groups[va])) == 2 and va.sum() == 20
    assert not set(groups[tr]) & set(groups[va])
    tr, va = split_groups(groups, 0.0, rng)
    assert tr.all() and not va.any()
    tr, va = split_groups(np.zeros(5), 0.5, rng)  # one trajectory: nothing to hold out
    assert tr.all()


@pytest.mark.parametrize("kind", ["X", "U"])
def test_path_windows_match_training_windows_after_rest(kind, rng):
    m = 2
    path = rng.normal(size=(6, 2))
    states = np.r_[np.zeros((m + 1, 2)), path]  # the robot rests before the path
    W, _, _, idx = make_windows(states, np.zeros((len(states), 1)), np.zeros(len(states)), m,
                                kind)
    P = path_windows(path, m, kind)
    assert P.shape == (6, m + 1, 4 if kind == "X" else 8)
    np.testing.assert_allclose(P, W[-6:])
    # with a history the first windows see it instead of the rest pose
    H = path_windows(path[3:], m, kind, history=path[:3])
    np.testing.assert_allclose(H, P[3:])


def test_log_dataset_pairs_each_window_with_its_command(log1):
    from softenvs.agents.seed000 import SequenceIK

    est = SequenceIK(m=1, epochs=1, verbose=False)
    W, Y, G, _ = est._dataset([log1])
    st = settle(log1, traj_len=est.traj_len)
    rel = st.rel("distal_tip")[:, :2]
    # window 0: U_1 = (X_0, X_1 - X_0) and U_2; target q_2 (the command at the newest step)
    np.testing.assert_allclose(W[0, 1, :2], rel[1])
    np.testing.assert_allclose(W[0, 1, :2] + W[0, 1, 4:6], rel[2])
    np.testing.assert_allclose(Y[0], st.u[2])
    assert len(W) == len(st) - 2 * len(np.unique(st.traj))  # m + 1 states start each run
