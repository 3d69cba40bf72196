"""Reading trunk-arm logs written by ``TrunkLog.save`` (below).

CSV columns ``t_s, u1..u12`` (kPa), then per frame role (``seg1_tip``..``seg3_tip``)
``<role>_{x,y,z}_mm`` (mm, base frame {S_0}) and ``<role>_q{w,x,y,z}`` (unit quaternion), then
``v1..v12`` (V). JSON sidecar of the same stem with ``roles`` (optional: roles are then read from
the header). Errors are one-line ValueErrors naming the file, and the row and column.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...logs import Log, check_command_range, read_robot_csv

ENV_ID = "TrunkArm-v0"


@dataclass
class TrunkLog(Log):
    """``softenvs.logs.Log`` plus the trunk's channels. u: kPa; pos: role -> (N, 3) mm in {S_0};
    quat: role -> (N, 4) orientation (w, x, y, z) of each frame; voltage: (N, 12) V of strips
    1-12. ``save`` writes the canonical CSV with ``<role>_q{w,x,y,z}`` and ``v1..v12`` columns."""

    quat: dict = field(default_factory=dict)
    voltage: np.ndarray = field(default_factory=lambda: np.zeros((0, 12)))

    def save(self, path) -> Path:
        """CSV at exactly ``path``, JSON sidecar beside it, both atomically."""
        from ...logs import write_log

        header = ["t_s"] + [f"u{i + 1}" for i in range(self.u.shape[1])]
        cols = [self.t, self.u]
        for r in self.roles:
            header += [f"{r}_{a}_mm" for a in "xyz"] + [f"{r}_q{a}" for a in "wxyz"]
            cols += [self.pos[r], self.quat[r]]
        header += [f"v{i + 1}" for i in range(self.voltage.shape[1])]
        rows = np.column_stack(cols + [self.voltage])
        return write_log(path, header, rows,
                         {"format": "softenvs-log/1", "roles": self.roles, **self.meta})


def load_trunk_log(path, n_chambers: int = 12, p_max_kpa: float | None = 120.0,
                   period: float | None = None) -> TrunkLog:
    """A TrunkLog from ``path`` (.csv, or its stem); ValueError on a malformed file. p_max_kpa:
    top of the pressure range checked (kPa); None leaves it to the caller (softenvs.logcheck).
    period: sampling period (s) replacing ``t_s`` by ``index * period`` (read_robot_csv)."""
    roles = []

    def want(header, meta):  # roles from the sidecar, else from the header
        roles[:] = meta.pop("roles", None) or [h[:-5] for h in header if h.endswith("_x_mm")]
        return (["t_s"] + [f"u{i + 1}" for i in range(n_chambers)]
                + [c for r in roles for c in [f"{r}_{a}_mm" for a in "xyz"]
                   + [f"{r}_q{a}" for a in "wxyz"]]
                + [f"v{i + 1}" for i in range(n_chambers)])

    path, data, meta = read_robot_csv(path, want, ENV_ID, min_rows=2, period=period)
    t, u = data[:, 0], data[:, 1:1 + n_chambers]
    if p_max_kpa is not None:
        check_command_range(path, u, 0.0, p_max_kpa, "pressure", "kPa")
    pos, quat, c = {}, {}, 1 + n_chambers
    for r in roles:
        pos[r], quat[r] = data[:, c:c + 3], data[:, c + 3:c + 7]
        c += 7
    return TrunkLog(t, u, pos, meta, quat=quat, voltage=data[:, c:c + n_chambers])


__all__ = ["load_trunk_log"]
