"""Checks that a log's commands can come from the robot, run by every loop command before any fit.

Two checks, both on the command columns of a loaded log (row numbers are the CSV's: the header
is row 1, the first sample row 2); each failure is one ``LogError`` line (the CLI exits 2):

1. **Range** (replay, compare, calibrate, diagnose, demo): every command lies in the robot's
   physical command range, a :class:`CommandRange` stated by the robot (from its spec, or from
   the model file's robot where that changes it): the pneumatic robots' pressures in
   ``[0, p_max]`` bar, PaulSegment's signed valve times in ``[-t_max, t_max]`` ms, the trunk's
   pressures in ``[0, p_max]`` kPa, the DTPM's servo pulse widths in ``[PWM_MIN, PWM_MAX]`` us.
   The error names the first offending row and column and how many rows offend. With
   ``allow=True`` (``--allow-out-of-range``) the commands are clipped into the range instead and
   one warning line goes to stderr: for a regulator known to saturate at its limits.
2. **Excitation** (calibrate, diagnose, demo: what fits): at least one command channel moves, and
   every channel that a fitted nominal parameter acts through moves. A channel *moves* when it
   takes more than one value and, where the robot has a rest level (no pressure, no inlet
   time), rises above it somewhere. Each nominal parameter states its channels
   (``NominalParam.channels``: command column indices; None: all of them); one whose channels
   never all move is named as "cannot be identified" (none of its channels moves) or "only
   partly excited" (some do). replay and compare fit nothing and check the range only.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from .logs import LogError


@dataclass(frozen=True)
class CommandRange:
    """A robot's physical command range: every column lies in [lo, hi] ``unit``.

    what: the quantity ("pressure", "valve time", "pulse width"); names: the log's column name
    per channel (u1..uN, or p1..pN in a raw korn2026 log); rest: the level at or below which a
    channel does nothing (0 bar, 0 ms of inlet time), None where every value acts (servo pulse).
    """

    lo: float
    hi: float
    unit: str
    what: str
    names: tuple[str, ...]
    rest: float | None = None

    def text(self) -> str:
        return f"[{self.lo:g}, {self.hi:g}] {self.unit}"


def pneumatic_range(robot, log=None) -> CommandRange:
    """Range of the flagship-path robots (SoftPneumatic*, FiberSPA): [0, robot.p_max] bar."""
    n = robot.n_chambers
    prefix = "p" if log is not None and log.meta.get("source_format") == "korn-raw" else "u"
    return CommandRange(0.0, float(robot.p_max), "bar", "pressure",
                        tuple(f"{prefix}{i + 1}" for i in range(n)), rest=0.0)


def _tol(rng: CommandRange) -> float:
    return 1e-6 + 1e-9 * (rng.hi - rng.lo)


def check_range(path, u: np.ndarray, rng: CommandRange, allow: bool = False) -> np.ndarray:
    """``u`` (N, nu) if every command is in ``rng``; clipped into it with a stderr warning when
    ``allow``; else LogError naming the first offending row and column and the count of rows."""
    u = np.asarray(u, float)
    if u.ndim != 2 or u.shape[1] != len(rng.names):
        raise LogError(f"{path}: {u.shape[1] if u.ndim == 2 else u.size} command columns, the "
                       f"robot has {len(rng.names)} ({', '.join(rng.names)})")
    tol = _tol(rng)
    bad = (u < rng.lo - tol) | (u > rng.hi + tol)
    rows = np.nonzero(bad.any(axis=1))[0]
    if not len(rows):
        return u
    r = int(rows[0])
    c = int(np.nonzero(bad[r])[0][0])
    v = u[r, c]
    sign = " (wrong sign)" if (v < 0 <= rng.lo) or (v > 0 >= rng.hi) else ""
    where = (f"row {r + 2} column {rng.names[c]}: {rng.what} {v:g} {rng.unit}{sign} outside "
             f"{rng.text()}; {len(rows)} of {len(u)} rows out of range")
    if not allow:
        raise LogError(f"{path}: {where} (--allow-out-of-range clips them)")
    print(f"softenvs: warning: {path}: {where}, clipped to the range (--allow-out-of-range)",
          file=sys.stderr)
    return np.clip(u, rng.lo, rng.hi)


def moving(u: np.ndarray, rng: CommandRange) -> np.ndarray:
    """(nu,) bool: the channel takes more than one value and rises above the rest level."""
    tol = max(1e-3 * (rng.hi - rng.lo), _tol(rng))
    u = np.asarray(u, float)
    m = np.ptp(u, axis=0) > tol
    if rng.rest is not None:
        m &= u.max(axis=0) > rng.rest + tol
    return m


def check_excitation(path, u: np.ndarray, rng: CommandRange, params) -> None:
    """LogError unless some channel moves; one warning line on stderr naming the channels that
    never move and the parameters of ``params`` that act only (cannot be identified) or partly
    through them. params: objects with ``name`` and ``channels`` (indices, None: all).

    Idle channels warn rather than refuse: lab logs often actuate one segment at a time (the
    korn2026 logs do), and gravity still constrains the idle segment's parameters; the fit's own
    interval check then flags what the log leaves unidentified."""
    u = np.asarray(u, float)
    m = moving(u, rng)
    idle = [i for i in range(len(m)) if not m[i]]
    if not idle:
        return

    why: dict[str, list[str]] = {}  # "constant 0" / "never above 0" -> the channels
    for i in idle:
        col = u[:, i]
        const = np.ptp(col) <= max(1e-3 * (rng.hi - rng.lo), _tol(rng))
        why.setdefault(f"constant {np.median(col):g}" if const else f"never above {rng.rest:g}",
                       []).append(rng.names[i])
    state = "; ".join(f"{', '.join(n)} {w}" for w, n in why.items()) + (
        f" {rng.unit} over all {len(u)} rows")
    if len(idle) == len(m):
        raise LogError(f"{path}: no command column moves ({state}): the log never actuates the "
                       f"robot, so no parameter can be identified")
    lost, partial = [], []
    for p in params or ():
        ch = range(len(m)) if getattr(p, "channels", None) is None else p.channels
        ch_idle = [c for c in ch if not m[c]]
        if ch_idle:
            (lost if len(ch_idle) == len(ch) else partial).append(p.name)
    if not (lost or partial):
        return
    names = ", ".join(rng.names[i] for i in idle)
    parts = ([f"cannot be identified: {', '.join(lost)}"] if lost else []) + (
        [f"only partly excited: {', '.join(partial)}"] if partial else [])
    print(f"softenvs: warning: {path}: column{'s' if len(idle) > 1 else ''} {names} never "
          f"move{'' if len(idle) > 1 else 's'} ({state}); {'; '.join(parts)} by their commands "
          "(the fit flags what the log leaves unidentified)", file=sys.stderr)


def check_log_commands(path, log, rng: CommandRange, params=None, allow: bool = False) -> None:
    """Both checks on ``log.u`` (clipped in place when ``allow``); the excitation check only when
    ``params`` (the nominal parameters a fit will fit) is given."""
    log.u = check_range(path, log.u, rng, allow)
    if params is not None:
        check_excitation(path, log.u, rng, params)


__all__ = ["CommandRange", "pneumatic_range", "check_range", "moving", "check_excitation",
           "check_log_commands"]
