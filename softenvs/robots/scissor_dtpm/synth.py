"""Synthetic measurement logs of the scissor DTPM, following seed 002's data protocol.

Protocol (Section III-C): the joint angles are assigned through PWM commands in [1100, 1700] us,
the platform position is read by motion capture once the mechanism is at rest, under the loads
M in {0, 50, 100, 150, 200, 300} g; the gravity sensor reports the load. Here: ``n_commands``
PWM pairs, split into six consecutive blocks, one per load (the operator changes the weight
between blocks; each block starts from the home pose), each command held ``settle_time`` = 2 s
and sampled once at the end of its hold (quasi-static). Commands are drawn uniformly over the
PWM square, or (``sampling="manipulability"``, the seed's proposal) with density proportional
to 1/w, w the paper's manipulability eq. (7), so folded (low-w) configurations get more samples.

``approach="bidirectional"`` (backlash protocol, as in bidirectional positioning tests):
every command is preceded by a pre-position command ``APPROACH_PWM`` = 50 us (5 deg, more than
any play) to a random side per servo, also held and measured, so each target is reached moving
up or down: where the joint friction holds a link (deployed, light), the side it rests on in
its play follows the approach direction, while a direct random sequence reaches those
deployed targets mostly from the folded side.

The loads are only carried when ``payload`` is among the effects (its ``mass_kg`` is then set
per block); without it every block is at 0 g. Output: a ``ScissorLog`` (a softenvs.logs.Log):
``t`` s, ``u`` PWM (us), ``pos["platform"]`` (X, Y, 0) mm in {B} (motion capture, with noise),
and ``channels``: ``load_g`` (gravity sensor, g), ``theta1_enc_deg``, ``theta2_enc_deg``
(encoder readings, deg).
"""

from __future__ import annotations

import numpy as np

from ...envs.base import parse_effects
from . import effects as _effects  # noqa: F401
from . import kinematics as K
from . import spec as dspec
from .logfile import ENV_ID, ScissorLog
from .sim import ScissorSim

LOADS_KG = (0.0, 0.05, 0.10, 0.15, 0.20, 0.30)
APPROACH_PWM = 50.0  # us (5 deg): bidirectional approach distance, larger than any play


def _commands(n: int, rng: np.random.Generator, sampling: str) -> np.ndarray:
    if sampling == "uniform":
        return rng.integers(K.PWM_MIN, K.PWM_MAX + 1, (n, 2)).astype(float)
    if sampling == "manipulability":
        out = []
        w_min = K.paper_manipulability(K.ANGLE_MIN, K.ANGLE_MIN)
        while len(out) < n:  # rejection sampling, acceptance w_min / w
            p = rng.integers(K.PWM_MIN, K.PWM_MAX + 1, 2).astype(float)
            w = K.paper_manipulability(*K.pwm_to_angle(p))
            if rng.uniform() < w_min / w:
                out.append(p)
        return np.array(out)
    raise ValueError(f"sampling must be 'uniform' or 'manipulability', got {sampling!r}")


def _approach(U: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Bidirectional approach: before every target a pre-position command APPROACH_PWM away
    from it on a random side per servo (clipped to the PWM range), so the target is reached
    moving up or down (the reversal that takes up a backlash); rows pre, target, pre, ..."""
    side = rng.choice([-1.0, 1.0], U.shape)
    pre = np.clip(U + side * APPROACH_PWM, K.PWM_MIN, K.PWM_MAX)
    out = np.empty((2 * len(U), 2))
    out[0::2], out[1::2] = pre, U
    return out


def synth(n_commands: int, seed: int, effects=None, sampling: str = "uniform",
          settle_time: float = 2.0, noise: bool = True,
          robot: dspec.RobotSpec | None = None, approach: str = "direct") -> ScissorLog:
    """A seed-002-protocol log of ``n_commands`` held PWM commands (see the module docstring).

    approach: "direct" (one row per command) or "bidirectional" (every command preceded by a
    pre-position row APPROACH_PWM to a random side per servo: 2 n rows, all measured)."""
    if int(n_commands) < 1:
        raise ValueError(f"n_commands must be >= 1, got {n_commands}")
    if settle_time <= 0:
        raise ValueError("settle_time must be positive (s)")
    if approach not in ("direct", "bidirectional"):
        raise ValueError(f"approach must be 'direct' or 'bidirectional', got {approach!r}")
    robot = robot or dspec.RobotSpec()
    rng = np.random.default_rng(seed)
    U = _commands(int(n_commands), rng, sampling)
    if approach == "bidirectional":
        U = _approach(U, rng)
    n = len(U)
    base = parse_effects(effects, robot)
    with_payload = any(type(e).load_param is not None for e in base)  # a load: payload
    blocks = np.array_split(np.arange(n), len(LOADS_KG))
    pos = np.zeros((n, 3))
    load = np.zeros(n)
    enc = np.zeros((n, 2))
    for b, idx in enumerate(blocks):
        if len(idx) == 0:
            continue
        effs = []
        for e in base:
            params = dict(e.to_dict())
            if type(e).load_param is not None:  # the protocol's load of block b
                params[type(e).load_param] = LOADS_KG[b]
            effs.append(type(e)(robot, **params))
        sim = ScissorSim(robot, effs)
        sim.reset(np.random.default_rng(rng.integers(2**63)))
        for i in idx:
            sim.command(U[i])
            sim.advance(settle_time)
            p, a, m = sim.measure(noise=noise)
            pos[i, :2] = p * 1e3
            enc[i] = np.rad2deg(a)
            load[i] = m * 1e3
    t = np.arange(n) * settle_time
    meta = {"env": ENV_ID, "source": f"softenvs scissor_dtpm synth seed={seed}",
            "effects": {e.name: e.to_dict() for e in base},
            "loads_g": [1e3 * m for m in LOADS_KG] if with_payload else [0.0],
            "approach": approach,
            "protocol": f"seed 002: {sampling} PWM pairs in [1100, 1700] us, six load blocks "
                        f"{[int(1e3 * m) for m in LOADS_KG]} g, hold {settle_time} s, one sample "
                        "at the end of each hold",
            "units": {"t_s": "s", "u": "PWM us (theta = (1750 - pwm)/10 deg)",
                      "positions": "mm, frame {B}: origin A1, X along A1A2, Y up",
                      "load_g": "g", "theta1_enc_deg": "deg", "theta2_enc_deg": "deg"}}
    return ScissorLog(t, U, {"platform": pos}, meta,
                      channels={"load_g": load, "theta1_enc_deg": enc[:, 0],
                                "theta2_enc_deg": enc[:, 1]})
