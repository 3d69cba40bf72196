"""Reading PAUL logs written by ``PaulLog.save`` (below).

CSV columns ``t_s, u1, u2, u3, tip_x_mm, tip_y_mm, tip_z_mm, v1_V, v2_V, v3_V`` (t s; u signed
valve times in ms, > 0 inlet, < 0 exhaust; tip mm in the base frame; cord voltages V), optionally
a last column ``load_segments`` (the recorded load: 0, 1 or 2 extra segments hung) and a JSON
sidecar of the same stem (optional: without it ``hold_s`` defaults to the spacing of the rows).
Errors are one-line ValueErrors naming the file, and the row and column where there is one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...logs import FORMAT, Log, check_command_range, read_robot_csv

ENV_ID = "PaulSegment-v0"
UNITS = {"t_s": "s", "u": "ms (signed valve time: > 0 inlet, < 0 exhaust)",
         "positions": "mm", "v": "V"}


@dataclass
class PaulLog(Log):
    """A softenvs.logs.Log whose commands are valve times (ms), plus the cord voltages.

    t (N,) s; u (N, 3) ms; pos {"tip": (N, 3) mm, base frame}; volts (N, 3) V; meta; load
    (N,) extra non-actuated segments hung below the segment on each row (count, the seed's load
    tests), or None where the log does not record it.
    """

    volts: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    load: np.ndarray | None = None

    def save(self, path) -> Path:
        """CSV ``t_s, u1..u3 (ms), tip_{x,y,z}_mm, v1_V..v3_V[, load_segments]`` and a JSON
        sidecar (``load_segments`` only where the log records the load); both atomically, the
        CSV at exactly ``path``."""
        from ...logs import write_log

        header = (["t_s", "u1", "u2", "u3"] + [f"tip_{a}_mm" for a in "xyz"]
                  + ["v1_V", "v2_V", "v3_V"])
        cols = [self.t, self.u, self.pos["tip"], self.volts]
        if self.load is not None:
            header.append("load_segments")
            cols.append(self.load)
        rows = np.column_stack(cols)
        meta = {"format": FORMAT, "units": UNITS, "roles": self.roles,
                **{k: v for k, v in self.meta.items() if k not in ("roles", "units")}}
        return write_log(path, header, rows, meta)


HEADER = (["t_s", "u1", "u2", "u3"] + [f"tip_{a}_mm" for a in "xyz"]
          + ["v1_V", "v2_V", "v3_V"])


def load_paul_log(path, t_max_ms: float | None = 1000.0, period: float | None = None) -> PaulLog:
    """A PaulLog from ``path`` (.csv, or its stem); ValueError on a malformed file. t_max_ms:
    the valve-time range checked (ms); None leaves it to the caller (softenvs.logcheck).
    period: sampling period (s) replacing ``t_s`` by ``index * period`` (read_robot_csv)."""
    path, data, meta = read_robot_csv(
        path, lambda header, _: HEADER + (["load_segments"] if header[-1:] == ["load_segments"]
                                          else []), ENV_ID, min_rows=2, period=period)
    t, u = data[:, 0], data[:, 1:4]
    if t_max_ms is not None:
        check_command_range(path, u, -t_max_ms, t_max_ms, "valve time", "ms", HEADER[1:4])
    load = None
    if data.shape[1] > len(HEADER):
        load = data[:, len(HEADER)].copy()
        bad = np.nonzero(~np.isin(load, (0.0, 1.0, 2.0)))[0]
        if len(bad):
            raise ValueError(f"{path}: row {bad[0] + 2} column load_segments: "
                             f"{load[bad[0]]:g} is not 0, 1 or 2 extra segments")
    meta.setdefault("hold_s", float(np.median(np.diff(t))))
    meta.pop("roles", None)
    return PaulLog(t, u, {"tip": data[:, 4:7]}, meta, data[:, 7:10], load)


__all__ = ["load_paul_log", "HEADER"]
