"""Time stamps as real logs have them: repeated, coarse or uneven, and the ``--period`` fallback.

Controllers often stamp rows coarsely (whole seconds, several rows per stamp) or sample
unevenly. Creep time constants (s), the delay (s) and drift are fitted against each row's time,
so a bad time column mis-fits them silently. :func:`examine` describes a time column
(:class:`TimeStamps`); :func:`check_time`, run by every log reader (softenvs.logs: canonical,
korn2026 raw and the PAUL/trunk/DTPM readers), decides:

- a stamp earlier than the one before: an error (one LogError line), with or without a period;
- repeated stamps (a zero time step): an error naming the first repeat, the rows per stamp and
  the stamps' resolution, unless a period is given;
- a period ``S`` (s, ``--period S``): the time becomes ``index * S`` (the file is not changed;
  ``meta["time_stamps"]`` records the stamps and the period);
- uneven sampling (coefficient of variation of the positive steps above :data:`UNEVEN_CV`):
  allowed (the replay times each row by its own stamp); the CLI warns in one line.
"""

from __future__ import annotations

import math
import sys
from dataclasses import asdict, dataclass, replace

import numpy as np

#: coefficient of variation (std / mean) of the positive time steps above which the sampling is
#: called uneven; real EM logs of the flagship have 0.002, every synthesised log 0
UNEVEN_CV = 0.1
#: candidate stamp resolutions (s): 1-2-5 steps from 10 us to 1000 s, and whole minutes
QUANTA_S = sorted([m * 10.0 ** k for k in range(-5, 4) for m in (1, 2, 5)] + [60.0, 600.0, 3600.0])


@dataclass(frozen=True)
class TimeStamps:
    """What a log's time column looks like (times in s; rows counted without the header)."""

    rows: int
    distinct_stamps: int
    zero_steps: int  # steps of 0 s (repeated stamps)
    first_repeat_row: int | None  # CSV row (header = row 1) of the first repeated stamp
    resolution_s: float | None  # largest of QUANTA_S every stamp (from the first) is a multiple of
    mean_step_s: float | None  # (last - first) / (rows - 1)
    median_step_s: float | None  # of the positive steps
    min_step_s: float | None
    max_step_s: float | None
    step_cv: float | None  # std / mean of the positive steps
    period_s: float | None = None  # --period: time replaced by index * period_s

    @property
    def repeats(self) -> bool:
        return self.zero_steps > 0

    @property
    def rows_per_stamp(self) -> float:
        return self.rows / max(self.distinct_stamps, 1)

    @property
    def coarse(self) -> bool:
        """The stamps' resolution is coarser than the sampling (several rows per stamp)."""
        return bool(self.repeats and self.resolution_s is not None and self.mean_step_s
                    and self.resolution_s > 1.5 * self.mean_step_s)

    @property
    def uneven(self) -> bool:
        return self.step_cv is not None and self.step_cv > UNEVEN_CV

    def describe(self) -> str:
        """The stamps in a few words: ``repeat (3.0 rows per stamp, 67 % zero steps, 1 s
        resolution)``, ``uneven (...)`` or ``regular (0.5 s steps)``."""
        res = f"{self.resolution_s:g} s resolution" if self.resolution_s else "fine resolution"
        if self.repeats:
            parts = [f"{self.rows_per_stamp:.1f} rows per stamp",
                     f"{100 * self.zero_steps / max(self.rows - 1, 1):.0f} % zero steps"]
            return "repeat (" + ", ".join(parts + ([res] if self.coarse else [])) + ")"
        if self.uneven:
            return (f"uneven (positive steps {self.min_step_s:.4g} to {self.max_step_s:.4g} s, "
                    f"median {self.median_step_s:.4g} s, {100 * self.step_cv:.0f} % variation "
                    f"> {100 * UNEVEN_CV:.0f} %)")
        if self.median_step_s is None:
            return "a single row"
        return f"regular ({self.median_step_s:.4g} s steps)"

    def as_dict(self, column: str | None = None) -> dict:
        """JSON-safe: the fields, the flags, the description (``text``) and the ``column``."""
        d = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
             for k, v in asdict(self).items()}
        d.update(column=column, rows_per_stamp=round(self.rows_per_stamp, 4), repeats=self.repeats,
                 coarse=self.coarse, uneven=self.uneven,
                 replaced_by_period=self.period_s is not None, text=self.describe())
        return d


def _resolution(t: np.ndarray) -> float | None:
    r = t - t[0]
    # 6-decimal CSV rounding plus a few ulps of the largest stamp (unix times: about 1e-6 s)
    tol = 1e-6 + 4 * float(np.spacing(np.abs(t).max()))
    best = None
    for q in QUANTA_S:
        if q < 20 * tol:
            continue
        if np.all(np.abs(r - q * np.round(r / q)) <= tol):
            best = q
    return best


def examine(t) -> TimeStamps:
    """A :class:`TimeStamps` of the time column ``t`` (N,) s (assumed not decreasing)."""
    t = np.asarray(t, float)
    dt = np.diff(t)
    zero = np.nonzero(dt == 0)[0]
    pos = dt[dt > 0]
    n = len(t)
    mean = pos.mean() if len(pos) else None
    return TimeStamps(
        rows=n, distinct_stamps=int(len(np.unique(t))), zero_steps=int(len(zero)),
        first_repeat_row=int(zero[0]) + 3 if len(zero) else None,
        resolution_s=_resolution(t) if n > 1 else None,
        mean_step_s=float((t[-1] - t[0]) / (n - 1)) if n > 1 else None,
        median_step_s=float(np.median(pos)) if len(pos) else None,
        min_step_s=float(pos.min()) if len(pos) else None,
        max_step_s=float(pos.max()) if len(pos) else None,
        step_cv=float(pos.std() / mean) if mean else None)


def check_period(period) -> float | None:
    """``period`` (s) as a float, None for None; ValueError unless a finite number > 0."""
    if period is None:
        return None
    try:
        x = float(period)
    except (TypeError, ValueError):
        x = math.nan
    if not math.isfinite(x) or x <= 0:
        raise ValueError(f"--period {period}: the sampling period must be a finite number of "
                         f"seconds > 0")
    return x


def check_time(path, t, col: str, period: float | None = None,
               error: type[Exception] = ValueError) -> tuple[np.ndarray, TimeStamps]:
    """(time (N,) s, :class:`TimeStamps`) of a log's time column ``t`` named ``col``.

    One-line ``error`` (the log readers pass their LogError) naming the file, row and column
    when a stamp is earlier than the one before, or when stamps repeat and no ``period`` is
    given. With ``period`` (s) the time is ``index * period`` (the caller keeps its own offset,
    e.g. a raw log's first unix time)."""
    LogError = error

    t = np.asarray(t, float)
    period = check_period(period)
    back = np.nonzero(np.diff(t) < 0)[0]
    if back.size:
        k = int(back[0])
        raise LogError(f"{path}: row {k + 3}, column {col!r}: time does not increase "
                       f"({t[k + 1]} after {t[k]})")
    ts = examine(t)
    if period is not None:
        return np.arange(len(t)) * period, replace(ts, period_s=period)
    if ts.repeats:
        raise LogError(f"{path}: row {ts.first_repeat_row}, column {col!r}: time does not "
                       f"increase: time stamps {ts.describe()}; pass --period S (the sampling "
                       f"period, s) to use the sample index")
    return t, ts


def entry(log) -> dict:
    """The ``time_stamps`` data check of a loaded log: ``meta["time_stamps"]`` as its reader
    recorded it, else the examined ``log.t``."""
    return log.meta.get("time_stamps") or examine(log.t).as_dict()


def print_notes(path, log, file=None) -> None:
    """One stderr line where a log's time needs the user's attention: the period that replaced
    the stamps, or uneven sampling. Nothing for regular stamps."""
    d = log.meta.get("time_stamps") or {}
    col = d.get("column") or "t_s"
    file = file or sys.stderr
    if d.get("replaced_by_period"):
        S, mean = d["period_s"], d.get("mean_step_s")
        off = (f" (not {S:g} s: check --period)" if mean and abs(mean - S) > 0.05 * S else "")
        print(f"softenvs: note: {path}: column {col!r} replaced by the sample index x {S:g} s "
              f"(--period); the stamps {d['text']}, mean step "
              f"{mean if mean is not None else float('nan'):.4g} s{off}", file=file)
    elif d.get("uneven"):
        print(f"softenvs: warning: {path}: column {col!r}: sampling {d['text']}; each row is "
              f"replayed at its own time (--period S would impose an even period)", file=file)


__all__ = ["TimeStamps", "UNEVEN_CV", "examine", "check_time", "check_period", "entry",
           "print_notes"]
