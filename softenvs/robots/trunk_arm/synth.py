"""Synthetic logs of the trunk arm following seed 003's actuation motifs (Section III-B).

Motifs (commands in kPa, 12 actuators, index 4 (segment - 1) + (actuator - 1)):

* ``sweep`` (inflation sweeps, ISw): one actuator of S3 at a time, 1 to 4, 0 -> 120 -> 0 kPa in
  10 kPa increments held 3 s each;
* ``step`` (inflation steps, ISt): actuator j of all three segments at 100 kPa for 15 s, then
  0 kPa for 15 s, j = 1..4;
* ``random`` (random actuations, RAs): every 3 s each of the 12 actuators is, independently with
  probability 1/2, inflated at a pressure uniform in 50-120 kPa or vented (the paper says "all
  12 actuators are randomly actuated at inflation pressures of 50 to 120 kPa"; which ones are
  on at a time is not stated: this is the reading used here);
* ``swing`` (swing inflations, SwI): as ``step`` with the neighbouring pairs 1+2, 2+3, 3+4, 4+1;
* ``extension`` (Ext): all actuators of S1 at 50 kPa for 15 s, then 0 kPa for 15 s; S2; S3.

``synth(n_commands, seed, effects=None, motif="mixed")`` concatenates motifs (``mixed``: the
order drawn from the seed, like the paper's concatenated training sequences) and truncates to
``n_commands`` holds; the arm is sampled every ``sample_period`` s (default 0.5 s) within each
hold, the first sample at the command instant (no delay: it already sees the command).
"""

from __future__ import annotations

import numpy as np

from . import spec as tspec
from .configuration import configuration_from_poses
from .logfile import ENV_ID, TrunkLog
from .sim import TrunkSimulator

MOTIFS = ("sweep", "step", "random", "swing", "extension")


def motif_commands(motif: str, rng: np.random.Generator, n_segments: int = 3,
                   p_max: float = 120.0) -> list[tuple[np.ndarray, float]]:
    """The (command kPa (12,), hold s) list of one motif."""
    nu = 4 * n_segments
    out: list[tuple[np.ndarray, float]] = []
    if motif == "sweep":
        levels = np.r_[np.arange(0, 121, 10), np.arange(110, -1, -10)].astype(float)
        for j in range(4):
            for p in levels:
                u = np.zeros(nu)
                u[4 * (n_segments - 1) + j] = min(p, p_max)
                out.append((u, 3.0))
    elif motif in ("step", "swing"):
        for j in range(4):
            u = np.zeros(nu)
            for s in range(n_segments):
                u[4 * s + j] = 100.0
                if motif == "swing":
                    u[4 * s + (j + 1) % 4] = 100.0
            out += [(u, 15.0), (np.zeros(nu), 15.0)]
    elif motif == "random":
        for _ in range(100):
            on = rng.random(nu) < 0.5
            out.append((np.where(on, rng.uniform(50.0, min(120.0, p_max), nu), 0.0), 3.0))
    elif motif == "extension":
        for s in range(n_segments):
            u = np.zeros(nu)
            u[4 * s:4 * s + 4] = 50.0
            out += [(u, 15.0), (np.zeros(nu), 15.0)]
    else:
        raise ValueError(f"unknown motif {motif!r}; choose one of {MOTIFS + ('mixed',)}")
    return out


def synth(n_commands: int, seed: int, effects=None, motif: str = "mixed",
          sample_period: float = 0.5, robot: tspec.RobotSpec | None = None) -> TrunkLog:
    """A log of ``n_commands`` holds of the given motif, measured as the seed's rig would be.

    Positions of {S_1..S_3} in mm (motion capture, 0.1 mm noise), orientations, and the 12
    divider voltages in V (2 mV noise); effects as for the env (names or {name: params}).
    """
    from ...envs.base import parse_effects

    if int(n_commands) < 1:
        raise ValueError(f"n_commands must be >= 1, got {n_commands}")
    if not sample_period > 0:
        raise ValueError(f"sample_period must be positive (s), got {sample_period}")
    if motif not in MOTIFS + ("mixed",):
        raise ValueError(f"unknown motif {motif!r}; choose one of {MOTIFS + ('mixed',)}")
    robot = robot or tspec.RobotSpec()
    rng = np.random.default_rng(seed)
    plan: list[tuple[np.ndarray, float]] = []
    while len(plan) < n_commands:
        m = motif if motif != "mixed" else MOTIFS[int(rng.integers(len(MOTIFS)))]
        plan += motif_commands(m, rng, robot.n_segments, robot.p_max)
    plan = plan[:int(n_commands)]
    effs = parse_effects(effects, robot)
    sim = TrunkSimulator(robot, effs)
    sim.reset(np.random.default_rng(rng.integers(2**63)))
    sim.solve_static()
    t, U, P, Q, V, qs = [], [], [], [], [], []
    for u, hold in plan:
        sim.command(u)
        n = max(1, int(round(hold / sample_period)))
        for k in range(n):
            if k:
                sim.advance(sample_period)
            sim.solve_static()
            pos, _ = sim.tip_poses()
            T = sim.frame_poses()
            pos = pos + sim.rng.normal(0.0, sim.measurement.noise_m, pos.shape)
            quat = np.array([_quat(R) for R in T[:, :3, :3]])
            t.append(sim.t)
            U.append(sim.commanded.copy())
            P.append(pos * 1e3)
            Q.append(quat)
            V.append(sim.voltages(noise=True))
            qs.append(configuration_from_poses(T, robot.L0, robot.d))
        sim.advance(sample_period)  # the rest of the hold before the next command
    roles = robot.tip_sensor_names()
    P, Q = np.array(P), np.array(Q)
    meta = {"env": ENV_ID, "source": f"softenvs.robots.trunk_arm.synth seed={seed} "
                                     f"motif={motif}",
            "units": {"t_s": "s", "u": "kPa", "positions": "mm", "quat": "1 (w, x, y, z)",
                      "voltage": "V"},
            "effects": [e.name for e in effs], "base_sensor": "base frame S0",
            "configuration_m": np.array(qs).tolist()}
    return TrunkLog(np.array(t), np.array(U), {r: P[:, i] for i, r in enumerate(roles)}, meta,
                    quat={r: Q[:, i] for i, r in enumerate(roles)}, voltage=np.array(V))


def _quat(R) -> np.ndarray:
    import mujoco

    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(R, float).reshape(-1))
    return q


__all__ = ["synth", "motif_commands", "MOTIFS", "TrunkLog"]
