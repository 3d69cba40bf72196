"""Synthetic logs of the FiberSPA module following seed 004's characterisation protocol.

Seed 004, Section 4.1: every chamber is preloaded with 0.05 bar; the chambers are actuated one at
a time with ascending then descending pressure sweeps (4 cycles per chamber), the tip reaching
steady state before the next pressure is sent; then two chambers together, u_i = u_j, for the
pairs (1, 2), (2, 3), (1, 3). The seed steps by the regulator resolution (0.00195 bar, about 180
levels per ascent); ``synth`` spreads ``n_commands`` over the same sweeps instead, with the number
of levels per ascent chosen so the whole protocol has at least ``n_commands`` commands, and cuts it
there.

Timing: a rest of ``rest`` samples at the preload, then each command held for ``hold`` samples
``dt`` s apart (default 4 x 0.5 s: 2 s, the env's settle time), replayed sample by sample through
the simulator like ``softenvs.replay.replay`` (command sent at its first sample, every sample
measured with the EM noise).

Output: a ``softenvs.logs.Log``: ``t`` (s), ``u`` (N, 3) commanded pressures (bar), role
``distal_tip`` positions (mm) of the tip EM sensor in the module's base frame, and meta with the
env id, units, protocol and the tip orientation the seed actually measures (``tip_theta_deg``,
``tip_phi_deg``: bending angle and bending-plane angle, deg, noise-free).
"""

from __future__ import annotations

import math

import numpy as np

from ...envs.base import parse_effects
from ...logs import Log
from ...sim.simulator import Simulator
from . import kinematics
from . import spec as fspec
from .env import _with_seed_defaults

ENV_ID = "FiberSPA-v0"
PAIRS = ((0, 1), (1, 2), (0, 2))


def sweep_protocol(n_commands: int, cycles: int = 4, preload: float = fspec.PRELOAD_BAR,
                   p_max: float = fspec.P_MAX_BAR) -> np.ndarray:
    """(n_commands, 3) bar: single-chamber sweeps (``cycles`` per chamber), then pair sweeps."""
    if int(n_commands) != n_commands or n_commands < 1:
        raise ValueError(f"n_commands must be a positive integer, got {n_commands!r}")
    if int(cycles) != cycles or cycles < 1:
        raise ValueError(f"cycles must be a positive integer, got {cycles!r}")
    n_sweeps = 3 * cycles + len(PAIRS)
    levels = max(2, math.ceil((n_commands / n_sweeps + 1) / 2))  # 2 L - 1 commands per sweep
    up = np.linspace(preload, p_max, levels)
    sweep = np.r_[up, up[-2::-1]]
    blocks = []
    for ch in range(3):
        for _ in range(cycles):
            b = np.full((len(sweep), 3), preload)
            b[:, ch] = sweep
            blocks.append(b)
    for i, j in PAIRS:
        b = np.full((len(sweep), 3), preload)
        b[:, i] = sweep
        b[:, j] = sweep
        blocks.append(b)
    return np.vstack(blocks)[:int(n_commands)]


def synth(n_commands: int, seed: int, effects=None, hold: int = 4, rest: int = 10,
          dt: float = 0.5, cycles: int = 4, robot=None) -> Log:
    """A seed-004 characterisation log of ``n_commands`` commands; ``seed`` fixes the noise.

    effects: as the env's argument (names get seed 004's parameters, spec.EFFECT_DEFAULTS).
    """
    if int(hold) != hold or hold < 1 or int(rest) != rest or rest < 0:
        raise ValueError("hold must be >= 1 and rest >= 0 samples")
    if not dt > 0:
        raise ValueError(f"dt must be positive (s), got {dt!r}")
    robot = robot if robot is not None else fspec.fiber_spa_robot()
    sim = Simulator(robot, parse_effects(_with_seed_defaults(effects), robot))
    U = sweep_protocol(n_commands, cycles, fspec.PRELOAD_BAR, robot.p_max)
    u = np.vstack([np.full((rest, 3), fspec.PRELOAD_BAR), np.repeat(U, hold, axis=0)])
    t = np.arange(len(u)) * dt
    sim.reset(np.random.default_rng(seed))
    pos = np.empty((len(t), 3))
    theta = np.empty(len(t))
    phi = np.empty(len(t))
    last = None
    for k in range(len(t)):
        if last is None or np.any(u[k] != last):
            sim.command(u[k])
            last = u[k]
        pos[k] = sim.measure(noise=True)[0]
        th, ph = kinematics.configuration_from_tip_rotation(sim.tip_poses()[1][0])
        theta[k], phi[k] = np.degrees(th), np.degrees(ph)
        if k + 1 < len(t):
            sim.advance(float(t[k + 1] - t[k]))
    return Log(t, u, {"distal_tip": pos * 1e3},
               {"env": ENV_ID, "source": f"softenvs.robots.fiber_spa.synth seed={seed}",
                "units": {"t_s": "s", "u": "bar", "positions": "mm",
                          "tip_theta_deg": "deg", "tip_phi_deg": "deg"},
                "effects": {e.name: e.to_dict() for e in sim.effects},
                "protocol": f"seed 004 sweeps: preload {fspec.PRELOAD_BAR} bar, {cycles} "
                            f"single-chamber cycles per chamber, then pairs (1,2), (2,3), (1,3); "
                            f"hold {hold} x {dt} s, rest {rest}",
                "tip_theta_deg": np.round(theta, 4).tolist(),
                "tip_phi_deg": np.round(phi, 4).tolist()})
