"""Synthetic PAUL logs following the seed's data protocol (seed 001, section 3.4).

Per sample point: (1) a random combination of inflation times in [0, 1000] ms in 50 ms steps,
never repeated; (2) full deflation first (all exhaust valves open 1000 ms; "the segment was
completely deflated to avoid hysteresis effects"), then the inflation; (3) after each command's
hold the tip position (camera, mm) and the three cord voltages (V) are recorded. The seed takes
about 5 s per point: here 2.5 s hold after the deflation and 2.5 s after the inflation.

Load tests (seed 001, section 4.3; ``loads``): the same points repeated with 0, 1 or 2 extra
non-actuated segments hung below the segment, the load recorded on every row (``load``, CSV
column ``load_segments``): a known experimental condition that the ``payload`` effect acts on
and the nominal model ignores. One load cannot tell a hung segment from a softer body; several
can.

Rows: two per point (deflation, inflation). ``t_s`` is when the row's command is sent, the
measured columns are read at the end of its hold (``t_s + hold_s``, in the sidecar), because a
valve command needs up to 1 s of air flow before the body settles.
"""

from __future__ import annotations

import numpy as np

from .env import PaulSegmentEnv
from .logfile import ENV_ID, PaulLog, UNITS


def synth(n_commands: int, seed: int, effects=None, hold_s: float = 2.5,
          noise: bool = True, loads=None) -> PaulLog:
    """A log of ``n_commands`` protocol points (2 rows each) from PaulSegment-v0.

    effects: as for the env (the hidden effects of the synthetic robot). hold_s: hold after each
    command (s), >= 1 s. noise: camera (0.5 mm) and INA (5 mV) noise. loads: None (the load is
    not recorded; a hidden ``payload`` hangs its ``segments``), or the seed's load tests, e.g.
    (0, 1, 2): the same ``n_commands`` points repeated under each load (extra non-actuated
    segments, recorded in the ``load`` column; the robot carries them where ``payload`` is
    among the effects), 2 n len(loads) rows. Same arguments, same log.
    """
    n = int(n_commands)
    if n != n_commands or n < 1:
        raise ValueError(f"n_commands must be a positive integer, got {n_commands!r}")
    if n > 21 ** 3:
        raise ValueError(f"n_commands {n} exceeds the {21 ** 3} distinct 50 ms combinations")
    env = PaulSegmentEnv(effects=effects, settle_time=hold_s, noise=noise)
    rng = np.random.default_rng(seed)
    combos = rng.choice(21 ** 3, size=n, replace=False)
    times = np.stack([combos // 441, (combos // 21) % 21, combos % 21], axis=1) * 50.0
    env.reset(seed=int(seed))
    deflate = np.full(3, -env.robot.t_max_ms)
    t, u, tip, volts, load = [], [], [], [], []
    for L in (None,) if loads is None else tuple(loads):
        if L is not None:
            env.sim.set_load(L)  # the operator hangs L extra segments (the valves are vented)
        for k in range(n):
            for cmd in (deflate, times[k]):
                t.append(env.sim.t)
                obs, *_ = env.step(cmd)
                u.append(cmd)
                volts.append(obs[:3])
                tip.append(obs[3:6] * 1e3)
                load.append(L)
    meta = {"env": ENV_ID, "source": f"synth(n_commands={n}, seed={seed}, effects={effects!r})",
            "units": UNITS, "hold_s": hold_s, "measured_at": "t_s + hold_s (end of the hold)",
            "protocol": "seed 001: full deflation, then unique inflation times on a 50 ms grid",
            "effects": [e.name for e in env.sim.effects]}
    if loads is not None:
        meta["loads_segments"] = [int(L) for L in loads]
    env.close()
    return PaulLog(np.array(t), np.array(u), {"tip": np.array(tip)}, meta, np.array(volts),
                   None if loads is None else np.array(load, float))
