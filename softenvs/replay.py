"""Replay a log's commands through a simulator at the log's own sample times, and synthesise logs.

``replay`` reproduces holds, delay and creep sample by sample: at each row the command is sent (if
it changed), the sensors are read, then time advances to the next row. ``synth`` draws commands
with the seed-000 protocol (per segment: 0, 1 or 2 active chambers with probabilities 0.05, 0.25,
0.7; pressures uniform over the range, 0.01 bar resolution) with the real logs' timing (a 35-sample
rest at zero, each command held for 6 samples of 0.5 s).
"""

from __future__ import annotations

import numpy as np

from .logs import Log

ROLES = {1: ["distal_tip"], 2: ["proximal_tip", "distal_tip"]}


def replay(sim, t: np.ndarray, u: np.ndarray, rng=None, noise: bool = False) -> np.ndarray:
    """Tip positions (N, n_tips, 3) in mm for commands u (N, nu) bar at times t (N,) s."""
    sim.reset(rng if rng is not None else np.random.default_rng(0))
    n = len(t)
    out = np.empty((n, len(sim.tip_sites), 3))
    last = None
    for k in range(n):
        if last is None or np.any(u[k] != last):
            sim.command(u[k])
            last = u[k]
        out[k] = sim.measure(noise=noise)
        if k + 1 < n:
            sim.advance(float(t[k + 1] - t[k]))
    return out * 1e3


def replay_static(sim, t: np.ndarray, u: np.ndarray, warm: np.ndarray | None = None,
                  tol: float | None = None):
    """``replay(sim, t, u)`` without noise for a softenvs ``Simulator``, faster: the command
    changes are found at once, the sites are read only after a solve and turned into tip
    positions for all samples together, and each solve can start from ``warm[k]`` (per-sample
    equilibria (N, nq) of a previous replay of the same log, e.g. with nearby parameters);
    ``tol``: the solver's force tolerance for this replay (a warm start stops just inside it,
    where a cold Newton solve overshoots far below: a tighter one keeps finite differences of
    warm-started replays as accurate). Returns (tip positions (N, n_tips, 3) mm, equilibria (N, nq))."""
    if tol is not None:
        sim.solver.tol = tol
    sim.reset(np.random.default_rng(0))
    n = len(t)
    changed = np.ones(n, bool)
    changed[1:] = np.any(u[1:] != u[:-1], axis=1)
    dts = np.diff(np.asarray(t, float)).tolist()
    d, tips, base = sim.data, sim.tip_sites, sim._base_site
    if warm is not None and warm.shape != (n, sim.model.nq):
        warm = None
    P = np.empty((n, len(tips), 3))
    Pb = np.empty((n, 3))
    Rb = np.empty((n, 9))
    Q = np.empty((n, sim.model.nq))
    for k in range(n):
        if changed[k]:
            sim.command(u[k])
        if sim.solve_static(None if warm is None else warm[k]) or k == 0:
            P[k] = d.site_xpos[tips]
            Pb[k] = d.site_xpos[base]
            Rb[k] = d.site_xmat[base]
            Q[k] = sim.q
        else:  # nothing changed since the last solve: data is as it left it
            P[k], Pb[k], Rb[k], Q[k] = P[k - 1], Pb[k - 1], Rb[k - 1], Q[k - 1]
        if k + 1 < n:
            sim.advance(dts[k])
    p_r = np.einsum("nki,nij->nkj", P - Pb[:, None], Rb.reshape(n, 3, 3))  # Rb.T @ (p - pb)
    return (p_r @ sim._R.T + sim._t0) * 1e3, Q


def replay_log(sim, log: Log, env_id: str, noise: bool = False, seed: int = 0) -> Log:
    pos = replay(sim, log.t, log.u, np.random.default_rng(seed), noise)
    roles = ROLES[pos.shape[1]]
    return Log(log.t.copy(), log.u.copy(), {r: pos[:, i] for i, r in enumerate(roles)},
               {"env": env_id, "source": f"replay of {log.meta.get('source', 'log')}",
                "effects": {e.name: e.to_dict() for e in sim.effects}})


def protocol_commands(n_segments: int, n_commands: int, p_max: float, rng,
                      segments=None) -> np.ndarray:
    """(n_commands, 3 * n_segments) bar; ``segments`` limits actuation to those indices."""
    segs = range(n_segments) if segments is None else segments
    U = np.zeros((n_commands, 3 * n_segments))
    for k in range(n_commands):
        for s in segs:
            n_act = rng.choice(3, p=[0.05, 0.25, 0.7])
            ch = rng.choice(3, size=n_act, replace=False)
            U[k, 3 * s + ch] = np.round(rng.uniform(0, p_max, n_act), 2)
    return U


def protocol_timeline(U: np.ndarray, hold: int = 6, rest: int = 35, dt: float = 0.5):
    """Expand commands into samples: (t (N,), u (N, nu))."""
    rows = [np.zeros(U.shape[1])] * rest + [u for u in U for _ in range(hold)]
    u = np.array(rows)
    return np.arange(len(u)) * dt, u


def synth(sim, env_id: str, n_commands: int, seed: int, segments=None) -> Log:
    rng = np.random.default_rng(seed)
    U = protocol_commands(sim.robot.n_segments, n_commands, sim.robot.p_max, rng, segments)
    t, u = protocol_timeline(U)
    pos = replay(sim, t, u, rng, noise=True)
    roles = ROLES[pos.shape[1]]
    return Log(t, u, {r: pos[:, i] for i, r in enumerate(roles)},
               {"env": env_id, "source": f"softenvs synth seed={seed}",
                "effects": {e.name: e.to_dict() for e in sim.effects},
                "protocol": "seed 000 random 0/1/2-chamber, hold 6 x 0.5 s, rest 35"})
