"""Crash-safe recording of canonical logs (softenvs.logs): one CSV row per sample, on disk at once.

:class:`Recorder` writes the JSON sidecar when it opens, then the CSV header, then one row per
:meth:`Recorder.append`; each row goes out in a single ``write`` followed by ``os.fsync``, so a
crash, a power cut after the row returned, or SIGKILL loses at most the row in flight and leaves a
file that :func:`softenvs.logs.load_log` reads. Columns: ``t_s`` (s since the first sample),
``u1..uN`` (bar, the commands in force), ``<role>_{x,y,z}_mm`` (mm, base sensor frame). Closing
rewrites the sidecar (atomically) with ``complete: true``, the row count and the reset times.

:class:`TableRecorder` is the same append-and-fsync discipline for a robot's own log format (a
fixed header whose first column is ``t_s``, e.g. the PAUL, DTPM and trunk logs of
softenvs.robots.*.logfile): the rows load with that robot's log reader at any moment.
"""

from __future__ import annotations

import datetime
import json
import math
import os
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from softenvs.logs import FORMAT
from softenvs.outputs import fsync_dir  # one directory fsync for every writer

__all__ = ["Recorder", "TableRecorder", "RecordError"]


class RecordError(ValueError):
    """A log that cannot be opened (it exists already, bad columns) or a sample that cannot be written."""


def _write_json_atomic(path: Path, doc: dict) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    data = (json.dumps(doc, indent=2) + "\n").encode("utf-8")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    try:
        _write_all(fd, data)
        os.fsync(fd)
    finally:
        os.close(fd)
    os.replace(tmp, path)
    fsync_dir(path.parent)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


class TableRecorder:
    """Append-only CSV with a fixed header (first column ``t_s``, s) and a JSON sidecar.

    Same crash safety as :class:`Recorder`: the sidecar (``recorder.complete: false``) and the header
    are on disk when the constructor returns; each :meth:`append` is one ``write`` plus ``fsync``.
    ``t_s`` is written relative to the first row and forced to increase by at least 1 us (the logs'
    readers reject non-increasing times). Non-finite values raise RecordError and write nothing.
    ``meta``: the sidecar's fields (``format`` defaults to softenvs.logs.FORMAT).
    """

    def __init__(self, path: str | Path, columns: Sequence[str], meta: dict | None = None, *,
                 overwrite: bool = False) -> None:
        path = Path(path)
        if path.suffix != ".csv":
            path = path.with_suffix(".csv")
        columns = [str(c) for c in columns]
        if not columns or columns[0] != "t_s" or len(set(columns)) != len(columns):
            raise RecordError(f"{path}: columns must be distinct and start with t_s, got {columns}")
        self.path, self.sidecar, self.columns = path, path.with_suffix(".json"), columns
        self.rows = 0
        self._t_first: float | None = None
        self._t_last = -math.inf
        self._fd: int | None = None
        self.meta = {"format": FORMAT, **(meta or {}),
                     "recorder": {"started_utc": datetime.datetime.now(datetime.timezone.utc)
                                  .isoformat(timespec="seconds"), "complete": False}}
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            flags = os.O_WRONLY | os.O_CREAT | os.O_APPEND | (os.O_TRUNC if overwrite else os.O_EXCL)
            self._fd = os.open(path, flags, 0o644)
        except FileExistsError:
            raise RecordError(f"{path} exists already; choose another log path (recordings are never overwritten)") from None
        except OSError as exc:
            raise RecordError(f"cannot create log {path}: {exc.strerror or exc}") from None
        try:
            _write_json_atomic(self.sidecar, self.meta)
            _write_all(self._fd, (",".join(columns) + "\n").encode("ascii"))
            os.fsync(self._fd)
            fsync_dir(path.parent)
        except BaseException:
            self.close_fd()
            raise

    @property
    def closed(self) -> bool:
        return self._fd is None

    def append(self, t_s: float, values: Sequence[float]) -> float:
        """Write one row (``t_s`` on any monotonic clock, s; ``values``: the other columns in order);
        returns the row's ``t_s`` relative to the first row."""
        if self._fd is None:
            raise RecordError(f"{self.path}: the recorder is closed")
        v = np.asarray(values, dtype=float).reshape(-1)
        if v.shape != (len(self.columns) - 1,):
            raise RecordError(f"{self.path}: a row needs {len(self.columns) - 1} values after t_s, got {v.shape[0]}")
        if not (math.isfinite(t_s) and np.all(np.isfinite(v))):
            bad = [c for c, x in zip(self.columns[1:], v) if not math.isfinite(x)]
            raise RecordError(f"{self.path}: refusing a row with NaN or inf (t={t_s}, columns {bad})")
        if self._t_first is None:
            self._t_first = float(t_s)
        rel = round(float(t_s) - self._t_first, 6)
        if rel <= self._t_last:
            rel = round(self._t_last + 1e-6, 6)
        _write_all(self._fd, (",".join(f"{x:.6f}" for x in (rel, *v)) + "\n").encode("ascii"))
        os.fsync(self._fd)
        self._t_last = rel
        self.rows += 1
        return rel

    def close(self, **meta: Any) -> None:
        """Close the CSV; rewrite the sidecar with ``complete: true``, the row count and ``meta``."""
        if self._fd is None:
            return
        self.close_fd()
        extra = meta.pop("_recorder_extra", {})
        self.meta.update(meta)
        self.meta["recorder"] = {**self.meta["recorder"], "complete": True, "rows": self.rows, **extra,
                                 "closed_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}
        _write_json_atomic(self.sidecar, self.meta)

    def close_fd(self) -> None:
        if self._fd is not None:
            try:
                os.close(self._fd)
            finally:
                self._fd = None

    def __enter__(self) -> "TableRecorder":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class Recorder(TableRecorder):
    """Append-only canonical log at ``path`` (``.csv`` is added if missing).

    ``nu``: number of commands; ``roles``: tracked points in column order; ``meta``: extra sidecar
    fields (env, source, base_sensor, ...). Refuses to overwrite an existing log unless
    ``overwrite``. Use as a context manager or call :meth:`close`.
    """

    def __init__(self, path: str | Path, nu: int, roles: Sequence[str], meta: dict | None = None, *,
                 overwrite: bool = False) -> None:
        if nu < 1 or not roles or len(set(roles)) != len(roles):
            raise RecordError(f"{Path(path).with_suffix('.csv')}: need at least one command and distinct roles, "
                              f"got nu={nu}, roles={list(roles)}")
        self.nu = int(nu)
        self.roles = list(roles)
        self._resets: list[float] = []
        self._pending_reset = False
        header = ["t_s"] + [f"u{i + 1}" for i in range(self.nu)] + [f"{r}_{a}_mm" for r in self.roles for a in "xyz"]
        meta = {"units": {"t_s": "s", "u": "bar", "positions": "mm"}, "roles": self.roles,
                **{k: v for k, v in (meta or {}).items() if k not in ("format", "units", "roles")}}
        super().__init__(path, header, meta, overwrite=overwrite)

    def mark_reset(self) -> None:
        """Note that the robot was reset before the next sample (kept in the sidecar on close)."""
        self._pending_reset = True

    def append(self, t_s: float, u: Sequence[float], positions_mm: Any) -> float:
        """Write one sample and fsync it; returns the row's ``t_s`` (s since the first sample).

        ``t_s``: the sample time on any monotonic clock (s); ``u``: the nu commands in force (bar);
        ``positions_mm``: (n_roles, 3) in role order, or {role: (3,)}. Non-finite values raise
        RecordError and write nothing (a log with NaN could not be loaded).
        """
        if self._fd is None:
            raise RecordError(f"{self.path}: the recorder is closed")
        if isinstance(positions_mm, dict):
            try:
                pos = np.array([positions_mm[r] for r in self.roles], dtype=float)
            except KeyError as exc:
                raise RecordError(f"{self.path}: sample lacks role {exc.args[0]!r}") from None
        else:
            pos = np.asarray(positions_mm, dtype=float)
        u = np.asarray(u, dtype=float).reshape(-1)
        if u.shape != (self.nu,) or pos.shape != (len(self.roles), 3):
            raise RecordError(f"{self.path}: sample shapes u {u.shape}, positions {pos.shape}; expected "
                              f"({self.nu},) and ({len(self.roles)}, 3)")
        if not (math.isfinite(t_s) and np.all(np.isfinite(u)) and np.all(np.isfinite(pos))):
            raise RecordError(f"{self.path}: refusing a sample with NaN or inf (t={t_s}, u={u}, positions={pos.tolist()})")
        rel = super().append(t_s, np.r_[u, pos.ravel()])
        if self._pending_reset:
            self._resets.append(rel)
            self._pending_reset = False
        return rel

    def close(self, **meta: Any) -> None:
        """Close the CSV and rewrite the sidecar with ``complete: true``, rows, reset times and ``meta``."""
        super().close(**meta, _recorder_extra={"resets_t_s": self._resets})
