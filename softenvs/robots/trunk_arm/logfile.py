"""Reading trunk-arm logs written by ``synth.TrunkLog.save``.

CSV columns ``t_s, u1..u12`` (kPa), then per frame role (``seg1_tip``..``seg3_tip``)
``<role>_{x,y,z}_mm`` (mm, base frame {S_0}) and ``<role>_q{w,x,y,z}`` (unit quaternion), then
``v1..v12`` (V). JSON sidecar of the same stem with ``roles`` (optional: roles are then read from
the header). Errors are one-line ValueErrors naming the file, and the row and column.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from .synth import ENV_ID, TrunkLog


def load_trunk_log(path, n_chambers: int = 12, p_max_kpa: float = 120.0) -> TrunkLog:
    """A TrunkLog from ``path`` (.csv, or its stem); ValueError on a malformed file."""
    path = Path(path)
    if path.suffix != ".csv":
        path = path.with_suffix(".csv")
    if not path.is_file():
        raise ValueError(f"{path}: no such log file")
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 3:
        raise ValueError(f"{path}: needs a header and at least 2 rows")
    header = [h.strip() for h in rows[0]]
    meta = {}
    side = path.with_suffix(".json")
    if side.is_file():
        try:
            meta = json.loads(side.read_text())
        except json.JSONDecodeError as e:
            raise ValueError(f"{side}: not valid JSON ({e})") from None
        if meta.get("env", ENV_ID) != ENV_ID:
            raise ValueError(f"{side}: env {meta.get('env')!r} is not {ENV_ID}")
    roles = meta.pop("roles", None) or [h[:-5] for h in header if h.endswith("_x_mm")]
    want = (["t_s"] + [f"u{i + 1}" for i in range(n_chambers)]
            + [c for r in roles for c in [f"{r}_{a}_mm" for a in "xyz"]
               + [f"{r}_q{a}" for a in "wxyz"]]
            + [f"v{i + 1}" for i in range(n_chambers)])
    if header != want:
        raise ValueError(f"{path}: header must be {','.join(want)}, got {','.join(header)}")
    data = np.zeros((len(rows) - 1, len(want)))
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(want):
            raise ValueError(f"{path}: row {i} has {len(row)} columns, expected {len(want)}")
        for j, v in enumerate(row):
            try:
                x = float(v)
            except ValueError:
                raise ValueError(f"{path}: row {i} column {want[j]}: not a number: {v!r}") \
                    from None
            if not np.isfinite(x):
                raise ValueError(f"{path}: row {i} column {want[j]}: not finite: {v!r}")
            data[i - 2, j] = x
    t = data[:, 0]
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if len(bad):
        raise ValueError(f"{path}: row {bad[0] + 3} column t_s: time does not increase")
    u = data[:, 1:1 + n_chambers]
    out = np.argwhere((u < -1e-6) | (u > p_max_kpa + 1e-6))
    if len(out):
        r, c = out[0]
        raise ValueError(f"{path}: row {r + 2} column u{c + 1}: pressure {u[r, c]} kPa outside "
                         f"[0, {p_max_kpa}]")
    pos, quat, c = {}, {}, 1 + n_chambers
    for r in roles:
        pos[r], quat[r] = data[:, c:c + 3], data[:, c + 3:c + 7]
        c += 7
    meta.setdefault("env", ENV_ID)
    return TrunkLog(t, u, pos, meta, quat=quat, voltage=data[:, c:c + n_chambers])


__all__ = ["load_trunk_log"]
