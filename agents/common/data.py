"""Datasets for quasi-static IK from canonical logs (seed 000, eqs. (1)-(3)).

- ``settle(log)``: one sample per command hold (its last sample, i.e. after settling), the rest
  pose (zero-pressure rest block), and trajectory ids.
- ``state_features``: X_k = (x, y, cos phi, sin phi), phi = atan2(y, x) (eq. 1); x, y in mm
  relative to the rest pose.
- ``u_features``: U_k = (X_{k-1}, X_k - X_{k-1}) (eq. 2).
- ``make_windows``: windows of m+1 consecutive feature vectors ending at k (eq. 3), each lying
  wholly inside one trajectory, paired with the command (or any target) at k.
- ``split_groups``: trajectory-wise train/validation split (90:10 by default).
- ``path_windows``: the same windows for a commanded path of targets, the robot resting at the
  origin before it starts (deployment).

A *trajectory* is a run of consecutive commands: one starts at each log and after each rest
(a zero-pressure block longer than two holds), and runs are cut every ``traj_len`` commands so
that a single long log still splits trajectory-wise.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from softenvs.logs import Log


@dataclass
class Settled:
    """Quasi-static samples of one or more logs.

    u (K, nu) bar: the command of each hold; pos {role: (K, 3)} mm: position at the end of the
    hold (base sensor frame); rest {role: (3,)} mm: mean rest pose; traj (K,) int: trajectory
    id; log_index (K,) int: which log; sources: each log's ``meta['source']``.
    """

    u: np.ndarray
    pos: dict[str, np.ndarray]
    rest: dict[str, np.ndarray]
    traj: np.ndarray
    log_index: np.ndarray
    sources: list = field(default_factory=list)
    meta: list = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.u)

    def rel(self, role: str) -> np.ndarray:
        """(K, 3) mm: positions of ``role`` relative to its rest pose."""
        return self.pos[role] - self.rest[role]

    def provenance(self) -> dict:
        return {"sources": list(self.sources),
                "envs": [m.get("env") for m in self.meta],
                "effects": [m.get("effects") for m in self.meta]}


def _blocks(log: Log) -> list[tuple[int, int]]:
    """(start, stop) sample ranges over which the command is constant."""
    idx = log.command_index()
    edges = np.r_[0, np.nonzero(np.diff(idx))[0] + 1, len(idx)]
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])]


def _hold_length(blocks) -> int:
    lens = np.array([b - a for a, b in blocks[1:]] or [blocks[0][1] - blocks[0][0]])
    vals, counts = np.unique(lens, return_counts=True)
    return int(vals[np.argmax(counts)])


def settle(logs, hold: int | None = None, traj_len: int = 50) -> Settled:
    """Settled samples of a log (or list of logs), one per command hold.

    hold: samples per command (default: the most common block length); a block of n holds of
    the same command counts as n commands. The leading zero-pressure block is the rest pose
    (mean of its second half, mm) and also the first sample of the first trajectory (command
    zero). traj_len: commands per trajectory chunk.
    """
    if isinstance(logs, Log):
        logs = [logs]
    if not logs:
        raise ValueError("settle needs at least one log")
    roles = logs[0].roles
    U, P, T, L, rests = [], {r: [] for r in roles}, [], [], []
    next_traj = 0
    for li, log in enumerate(logs):
        if log.roles != roles:
            raise ValueError(f"log {li} tracks {log.roles}, log 0 tracks {roles}")
        blocks = _blocks(log)
        h = hold or _hold_length(blocks)
        a0, b0 = blocks[0]
        if np.any(np.abs(log.u[a0]) > 1e-9):
            raise ValueError(f"log {li} ({log.meta.get('source', '?')}): does not start with a "
                             "zero-pressure rest block, so its rest pose is unknown")
        half = a0 + (b0 - a0) // 2
        rests.append({r: log.pos[r][half:b0].mean(axis=0) for r in roles})
        run = 0
        for bi, (a, b) in enumerate(blocks):
            n = max(1, int(round((b - a) / h)))
            is_rest = bi > 0 and not np.any(np.abs(log.u[a]) > 1e-9) and (b - a) > 2 * h
            if bi == 0 or is_rest:
                ends = [b - 1]  # a rest: one sample, and a new trajectory starts here
                run = 0
                next_traj += 1
            else:
                ends = [a + min((j + 1) * h, b - a) - 1 for j in range(n)]
            for e in ends:
                if run == traj_len:
                    run = 0
                    next_traj += 1
                U.append(log.u[e])
                for r in roles:
                    P[r].append(log.pos[r][e])
                T.append(next_traj - 1)
                L.append(li)
                run += 1
    rest = {r: np.mean([x[r] for x in rests], axis=0) for r in roles}
    return Settled(np.array(U), {r: np.array(v) for r, v in P.items()}, rest,
                   np.array(T, int), np.array(L, int),
                   [lg.meta.get("source") for lg in logs], [dict(lg.meta) for lg in logs])


def state_features(xy: np.ndarray) -> np.ndarray:
    """Eq. (1): (..., 2) mm -> (..., 4) = (x, y, cos phi, sin phi), phi = atan2(y, x)."""
    xy = np.asarray(xy, float)
    phi = np.arctan2(xy[..., 1], xy[..., 0])
    return np.concatenate([xy, np.cos(phi)[..., None], np.sin(phi)[..., None]], axis=-1)


def u_features(X: np.ndarray) -> np.ndarray:
    """Eq. (2): states X (K, d) of one trajectory -> U (K-1, 2d) = (X_{k-1}, X_k - X_{k-1})
    for k = 1..K-1."""
    X = np.asarray(X, float)
    return np.concatenate([X[:-1], X[1:] - X[:-1]], axis=-1)


def step_features(states: np.ndarray, kind: str) -> np.ndarray:
    """Per-step inputs of one trajectory. states (K, S, 2) mm for S segments.

    kind "X": (K, 4S), step k is [X_1,k ... X_S,k]; kind "U": (K-1, 8S), step k-1 is
    [U_1,k ... U_S,k] for k = 1..K-1 (the first state only serves as X_0); "raw": the states
    flattened, (K, 2S) (pressures for the crosstalk predictor)."""
    states = np.asarray(states, float)
    if states.ndim == 2:
        states = states[:, None, :]
    if kind == "raw":
        return states.reshape(len(states), states.shape[1] * states.shape[2])
    X = state_features(states)  # (K, S, 4)
    S = states.shape[1]
    if kind == "X":
        return X.reshape(len(X), 4 * S)
    if kind == "U":
        U = np.concatenate([X[:-1], X[1:] - X[:-1]], axis=-1)  # (K-1, S, 8)
        return U.reshape(len(U), 8 * S)
    raise ValueError(f"input must be 'X' or 'U', got {kind!r}")


def make_windows(states: np.ndarray, targets: np.ndarray, traj: np.ndarray, m: int,
                 kind: str = "U"):
    """Windows (eq. 3) that never cross a trajectory boundary.

    states (K, S, 2) or (K, 2) mm (or (K, n) pressures with kind "raw"); targets (K, o);
    traj (K,) ids (equal ids must be contiguous). Returns (W (n, m+1, d), Y (n, o),
    groups (n,), index (n,)): W[i] holds the steps k-m..k (oldest first) of sample index[i],
    Y[i] = targets[index[i]], groups[i] its trajectory id. With kind "U" a window needs the
    states k-m-1..k, so each trajectory yields K_t - m - 1 windows; with "X"/"raw", K_t - m.
    """
    if m < 0:
        raise ValueError(f"window m must be >= 0, got {m}")
    states = np.asarray(states, float)
    targets = np.asarray(targets, float)
    traj = np.asarray(traj)
    if len(states) != len(targets) or len(states) != len(traj):
        raise ValueError("states, targets and traj must have the same length")
    change = np.nonzero(np.diff(traj))[0] + 1
    starts, stops = np.r_[0, change], np.r_[change, len(traj)]
    if len(np.unique(traj)) != len(starts):
        raise ValueError("trajectory ids must be contiguous")
    W, Y, G, I = [], [], [], []
    lag = 1 if kind == "U" else 0
    for a, b in zip(starts, stops):
        F = step_features(states[a:b], kind)  # step j of F ends at state a + j + lag
        for j in range(m, len(F)):
            W.append(F[j - m:j + 1])
            k = a + j + lag
            Y.append(targets[k])
            G.append(traj[a])
            I.append(k)
    d = step_features(states[:2], kind).shape[-1] if len(states) >= 2 else 0
    if not W:
        return (np.zeros((0, m + 1, d)), np.zeros((0, targets.shape[-1])), np.zeros(0, int),
                np.zeros(0, int))
    return np.array(W), np.array(Y), np.array(G), np.array(I)


def split_groups(groups: np.ndarray, val_fraction: float, rng: np.random.Generator):
    """Trajectory-wise split: boolean masks (train, val) over samples; whole groups go to one
    side. ``val_fraction`` 0 gives an empty validation set; otherwise at least one group (and at
    least one training group) is held out."""
    groups = np.asarray(groups)
    ids = np.unique(groups)
    if val_fraction <= 0 or len(ids) < 2:
        return np.ones(len(groups), bool), np.zeros(len(groups), bool)
    n_val = int(np.clip(round(val_fraction * len(ids)), 1, len(ids) - 1))
    val_ids = rng.choice(ids, size=n_val, replace=False)
    val = np.isin(groups, val_ids)
    return ~val, val


def path_windows(states: np.ndarray, m: int, kind: str = "U", history=None) -> np.ndarray:
    """Windows for a commanded path: states (T, S, 2) or (T, 2) mm (targets relative to rest).

    The robot is assumed at rest (the origin) before the path unless ``history`` (earlier
    states, oldest first, same trailing shape) is given; returns (T, m+1, d)."""
    states = np.asarray(states, float)
    if kind != "raw" and states.ndim == 2:
        states = states[:, None, :]
    pad = m + (1 if kind == "U" else 0)
    if history is None or len(history) == 0:
        hist = np.zeros((pad,) + states.shape[1:])
    else:
        hist = np.asarray(history, float).reshape((-1,) + states.shape[1:])
        if len(hist) < pad:
            hist = np.concatenate([np.zeros((pad - len(hist),) + states.shape[1:]), hist])
        hist = hist[len(hist) - pad:] if pad else hist[:0]
    full = np.concatenate([hist, states])
    F = step_features(full, kind)
    T = len(states)
    start = len(F) - T
    return np.stack([F[start + t - m:start + t + 1] for t in range(T)])


__all__ = ["Settled", "settle", "state_features", "u_features", "step_features", "make_windows",
           "split_groups", "path_windows"]
