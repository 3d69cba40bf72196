"""Seeds 001-003's data-collection protocols on their hardware backends, recorded in each robot's own log.

Each runner drives a backend of :mod:`softenvs.hw.paul`, :mod:`softenvs.hw.dtpm` or :mod:`softenvs.hw.trunk`
and appends every sample to a :class:`~softenvs.hw.record.TableRecorder` whose columns are those the
robot's reader expects (``softenvs.robots.<robot>.logfile``), so ``softenvs diagnose/calibrate --env
<ID> LOG`` reads the log as it is being written (and after a crash or SIGKILL).

- seed 001, PAUL (:func:`paul_commands`, :func:`run_paul_protocol`): unique random combinations of
  inflation times on a 50 ms grid in [0, max_inflate_ms] (the draw of
  ``softenvs.robots.paul_segment.synth``), each point preceded by a full deflation (exhausts open
  ``max_exhaust_ms``); two rows per point, ``t_s`` at the command, readings at the end of the hold.
- seed 002, DTPM (:func:`dtpm_commands`, :func:`run_dtpm_protocol`): PWM pairs drawn by
  ``softenvs.robots.scissor_dtpm.synth._commands`` (manipulability-guided by default) split into
  consecutive load blocks (``np.array_split``, as the synth and the diagnosis loop split them); before
  each block the operator puts the block's load on the platform and confirms, the gravity sensor must
  then read it within a tolerance; each block starts from the home pose; one row per command.
- seed 003, trunk (:func:`trunk_plan`, :func:`run_trunk_protocol`): the actuation motifs of
  ``softenvs.robots.trunk_arm.synth.motif_commands`` (``mixed``: the motif order drawn from the seed
  as the synth draws it), sampled every ``sample_period`` s within each hold, first sample at the
  command instant.

Units: valve times ms, PWM us, pressures kPa, positions mm in the logs (the robots' log formats),
loads g, angles deg, voltages V, times s.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

__all__ = ["PAUL_GRID_MS", "paul_commands", "paul_columns", "run_paul_protocol", "dtpm_commands", "dtpm_columns",
           "run_dtpm_protocol", "trunk_plan", "trunk_columns", "run_trunk_protocol", "LoadNotConfirmed"]

PAUL_GRID_MS = 50
"""Seed 001's inflation-time grid (ms): the synth's 21 levels in [0, 1000] ms."""

Progress = Callable[[int, int], None]


class LoadNotConfirmed(Exception):
    """The operator did not confirm a seed-002 load block (input ended, or the sensor disagreed)."""


# ------------------------------------------------------------------------------------------ seed 001

def paul_commands(n_points: int, seed: int, max_inflate_ms: float = 1000.0, grid_ms: int = PAUL_GRID_MS) -> np.ndarray:
    """(n_points, 3) ms: distinct inflation-time combinations on the ``grid_ms`` grid in [0, max_inflate_ms].

    For max_inflate_ms = 1000 the same draw, seed for seed, as softenvs.robots.paul_segment.synth.synth.
    ValueError if there are fewer distinct combinations than points.
    """
    levels = int(np.floor(max_inflate_ms / grid_ms + 1e-9)) + 1
    n = int(n_points)
    if n < 1:
        raise ValueError(f"the number of points must be at least 1, got {n_points!r}")
    if n > levels ** 3:
        raise ValueError(f"{n} points exceed the {levels ** 3} distinct {grid_ms} ms combinations in "
                         f"[0, {max_inflate_ms:g}] ms")
    combos = np.random.default_rng(seed).choice(levels ** 3, size=n, replace=False)
    return np.stack([combos // levels ** 2, (combos // levels) % levels, combos % levels], axis=1) * float(grid_ms)


def paul_columns() -> list[str]:
    from softenvs.robots.paul_segment.logfile import HEADER

    return list(HEADER)


def run_paul_protocol(backend, times_ms: np.ndarray, hold_s: float, recorder, progress: Progress | None = None) -> None:
    """Reset (vent), then per point: full deflation, hold; the inflation times, hold; one row after each.

    Row: t_s (when the command is sent), the valve times sent (ms, deflation negative), tip (mm, camera),
    cord voltages (V), read at the end of the hold (``settle``: at least until the pulse is over).
    """
    times_ms = np.asarray(times_ms, float)
    if times_ms.ndim != 2 or times_ms.shape[1] != 3:
        raise ValueError(f"inflation times must have shape (N, 3), got {times_ms.shape}")
    if not hold_s > 0:
        raise ValueError(f"the hold must be positive (s), got {hold_s!r}")
    deflate = np.full(3, -float(backend.rig.max_exhaust_ms))
    backend.reset()
    n = len(times_ms)
    for k, u in enumerate(times_ms):
        for cmd in (deflate, u):
            t = backend.t
            backend.command(cmd)
            backend.settle(hold_s)
            tip_mm = backend.tip_poses()[0][0] * 1e3
            recorder.append(t, np.r_[backend.commanded, tip_mm, backend.read_sensors()])
        if progress is not None:
            progress(k + 1, n)


# ------------------------------------------------------------------------------------------ seed 002

def dtpm_commands(n_commands: int, seed: int, sampling: str = "manipulability") -> np.ndarray:
    """(n, 2) us: seed 002's PWM pairs in [1100, 1700] us, drawn as softenvs' synth draws them."""
    from softenvs.robots.scissor_dtpm.synth import _commands

    if int(n_commands) < 1:
        raise ValueError(f"the number of commands must be at least 1, got {n_commands!r}")
    return _commands(int(n_commands), np.random.default_rng(seed), sampling)


def dtpm_columns() -> list[str]:
    from softenvs.robots.scissor_dtpm.logfile import HEADER

    return list(HEADER)


def run_dtpm_protocol(backend, pwm_us: np.ndarray, loads_g, hold_s: float, recorder,
                      confirm_load: Callable[[int, float, float | None], bool], *, tolerance_g: float = 5.0,
                      progress: Progress | None = None) -> None:
    """The commands in ``len(loads_g)`` consecutive blocks, block b under ``loads_g[b]`` (g).

    Before each block the servos go home (``reset``) and ``confirm_load(b, load_g, last_reading_g)`` is
    called until the gravity sensor reads the load within ``tolerance_g`` (``last_reading_g``: None on the
    first ask, else the reading that disagreed); it returns False to give up (LoadNotConfirmed). Then per
    command: send, hold ``hold_s``, read; row: t_s (the command), PWM sent (us), platform (X, Y, 0) mm
    (forward kinematics of the encoders), load (g), encoder angles (deg).
    """
    pwm_us = np.asarray(pwm_us, float)
    loads = [float(x) for x in loads_g]
    if pwm_us.ndim != 2 or pwm_us.shape[1] != 2:
        raise ValueError(f"PWM commands must have shape (N, 2), got {pwm_us.shape}")
    if not loads or len(loads) > len(pwm_us):
        raise ValueError(f"need between 1 and {len(pwm_us)} loads (one block each), got {len(loads)}")
    if not hold_s > 0:
        raise ValueError(f"the hold must be positive (s), got {hold_s!r}")
    n = len(pwm_us)
    done = 0
    for b, idx in enumerate(np.array_split(np.arange(n), len(loads))):
        backend.reset()
        reading = None
        while True:
            if not confirm_load(b, loads[b], reading):
                raise LoadNotConfirmed(f"load block {b + 1} ({loads[b]:g} g) was not confirmed")
            backend.solve_static()
            reading = backend.load_reading() * 1e3
            if abs(reading - loads[b]) <= tolerance_g:
                break
        for i in idx:
            t = backend.t
            backend.command(pwm_us[i])
            backend.advance(hold_s)
            backend.solve_static()
            xy_mm = backend.platform_position() * 1e3
            enc = np.rad2deg(backend.encoder_angles())
            recorder.append(t, np.r_[backend.commanded, xy_mm, 0.0, backend.load_reading() * 1e3, enc])
            done += 1
            if progress is not None:
                progress(done, n)


# ------------------------------------------------------------------------------------------ seed 003

def trunk_plan(motif: str, n_commands: int | None, seed: int, p_max_kpa: float = 120.0,
               hold_s: float | None = None) -> list[tuple[np.ndarray, float]]:
    """[(command kPa (12,), hold s)]: seed 003's motif (or ``mixed``), truncated to ``n_commands`` holds.

    ``n_commands`` None: one pass of the motif (``mixed``: each of the five once, in an order drawn from
    the seed). ``hold_s``: replaces every motif hold (default: the motif's 3 s or 15 s).
    """
    from softenvs.robots.trunk_arm.synth import MOTIFS, motif_commands

    if motif not in MOTIFS + ("mixed",):
        raise ValueError(f"unknown motif {motif!r}; choose one of {', '.join(MOTIFS + ('mixed',))}")
    rng = np.random.default_rng(seed)
    plan: list[tuple[np.ndarray, float]] = []
    if n_commands is None:
        order = list(MOTIFS) if motif == "mixed" else [motif]
        if motif == "mixed":
            order = [order[i] for i in rng.permutation(len(order))]
        for m in order:
            plan += motif_commands(m, rng, 3, p_max_kpa)
    else:
        if int(n_commands) < 1:
            raise ValueError(f"the number of commands must be at least 1, got {n_commands!r}")
        while len(plan) < n_commands:  # as synth.synth draws the mixed order
            m = motif if motif != "mixed" else MOTIFS[int(rng.integers(len(MOTIFS)))]
            plan += motif_commands(m, rng, 3, p_max_kpa)
        plan = plan[:int(n_commands)]
    if hold_s is not None:
        plan = [(u, float(hold_s)) for u, _ in plan]
    return plan


def trunk_columns(roles) -> list[str]:
    return (["t_s"] + [f"u{i + 1}" for i in range(12)]
            + [c for r in roles for c in [f"{r}_{a}_mm" for a in "xyz"] + [f"{r}_q{a}" for a in "wxyz"]]
            + [f"v{i + 1}" for i in range(12)])


def run_trunk_protocol(backend, plan, sample_period_s: float, recorder, progress: Progress | None = None) -> None:
    """Reset (vent), then per (u, hold): command, and sample every ``sample_period_s`` within the hold.

    ``round(hold / period)`` samples per hold (at least one), the first at the command instant; row: t_s,
    the kPa sent, per frame S1..S3 position (mm, base frame {S_0}) and quaternion (w, x, y, z), the 12
    strip voltages (V). The rest of the hold is waited before the next command.
    """
    import mujoco

    if not sample_period_s > 0:
        raise ValueError(f"the sample period must be positive (s), got {sample_period_s!r}")
    backend.reset()
    n = len(plan)
    for k, (u, hold) in enumerate(plan):
        backend.command(u)
        for j in range(max(1, int(round(hold / sample_period_s)))):
            if j:
                backend.advance(sample_period_s)
            backend.solve_static()
            pos, rot = backend.tip_poses()
            cols = []
            for p, R in zip(pos, rot):
                q = np.zeros(4)
                mujoco.mju_mat2Quat(q, np.asarray(R, float).reshape(-1))
                cols += [p * 1e3, q]
            recorder.append(backend.t, np.concatenate([backend.commanded, *cols, backend.voltages()]))
        backend.advance(sample_period_s)
        if progress is not None:
            progress(k + 1, n)
