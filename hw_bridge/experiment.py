"""The seeds' data-collection protocols as command sequences, and running one on a backend.

- seed 000 (``random_commands``): per segment 0, 1 or 2 active chambers with probabilities 0.05,
  0.25, 0.7, pressures uniform in the safe range at 0.01 bar resolution
  (softenvs.replay.protocol_commands); each command is held ``hold_s`` (2 s) before the reading.
- seed 004 (``sweep_commands``): for each chamber in turn, ``cycles`` (4) ascending then
  descending sweeps from the preload (0.05 bar, every chamber) to the top of the range, in steps of
  the regulator resolution (0.00195 bar) or over ``levels`` evenly spaced pressures; each level is
  held until the reading.

Pressures in bar, times in s.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

__all__ = ["random_commands", "sweep_commands", "run_protocol", "SEED004_STEP_BAR", "SEED004_PRELOAD_BAR"]

SEED004_STEP_BAR = 0.00195
"""Resolution of seed 004's 8-bit regulators (bar): its sweep step."""

SEED004_PRELOAD_BAR = 0.05
"""Seed 004's preload of every chamber (bar)."""


def random_commands(n_segments: int, n_commands: int, p_max: float, seed: int) -> np.ndarray:
    """(n_commands, 3 n_segments) bar: seed 000's random 0/1/2-chamber patterns in [0, p_max]."""
    from softenvs.replay import protocol_commands

    return protocol_commands(n_segments, n_commands, p_max, np.random.default_rng(seed))


def sweep_commands(n_channels: int, p_max: float, *, preload: float = SEED004_PRELOAD_BAR, cycles: int = 4,
                   levels: int | None = None, step: float = SEED004_STEP_BAR) -> np.ndarray:
    """(N, n_channels) bar: per channel, ``cycles`` x (ascend preload -> p_max, descend -> preload).

    The other channels stay at ``preload``. ``levels``: pressures per ascent (>= 2), else ``step`` bar
    apart (the last level is p_max). A descent starts one level below p_max and ends at the preload.
    """
    if not 0 <= preload < p_max:
        raise ValueError(f"the preload {preload:g} bar must lie in [0, {p_max:g}) bar")
    if cycles < 1:
        raise ValueError(f"cycles must be at least 1, got {cycles}")
    if levels is not None:
        if levels < 2:
            raise ValueError(f"levels must be at least 2, got {levels}")
        up = np.linspace(preload, p_max, levels)
    else:
        if not step > 0:
            raise ValueError(f"step must be positive, got {step!r}")
        up = preload + step * np.arange(int(np.floor((p_max - preload) / step + 1e-9)) + 1)
        if p_max - up[-1] > 1e-9:
            up = np.r_[up, p_max]
    one_cycle = np.r_[up, up[-2::-1]]
    rows = []
    for ch in range(n_channels):
        for _ in range(cycles):
            block = np.full((len(one_cycle), n_channels), preload)
            block[:, ch] = one_cycle
            rows.append(block)
    return np.vstack(rows)


def run_protocol(backend, commands: np.ndarray, hold_s: float,
                 progress: Callable[[int, int], None] | None = None) -> None:
    """Reset (vent, rest), then for each row: command, hold ``hold_s`` s, read the tracker.

    ``progress(k, n)`` is called after each reading. The backend records when it has a recorder.
    """
    commands = np.asarray(commands, float)
    if commands.ndim != 2 or commands.shape[1] != backend.nu:
        raise ValueError(f"commands must have shape (N, {backend.nu}), got {commands.shape}")
    if not hold_s > 0:
        raise ValueError(f"the hold must be positive (s), got {hold_s!r}")
    backend.reset()
    n = len(commands)
    for k, u in enumerate(commands):
        backend.command(u)
        backend.advance(hold_s)
        backend.solve_static()
        if progress is not None:
            progress(k + 1, n)
