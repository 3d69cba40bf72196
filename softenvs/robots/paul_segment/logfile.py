"""Reading PAUL logs written by ``synth.PaulLog.save``.

CSV columns ``t_s, u1, u2, u3, tip_x_mm, tip_y_mm, tip_z_mm, v1_V, v2_V, v3_V`` (t s; u signed
valve times in ms, > 0 inlet, < 0 exhaust; tip mm in the base frame; cord voltages V) and a JSON
sidecar of the same stem (optional: without it ``hold_s`` defaults to the spacing of the rows).
Errors are one-line ValueErrors naming the file, and the row and column where there is one.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from ...logs import FORMAT
from .synth import ENV_ID, PaulLog

HEADER = (["t_s", "u1", "u2", "u3"] + [f"tip_{a}_mm" for a in "xyz"]
          + ["v1_V", "v2_V", "v3_V"])


def load_paul_log(path, t_max_ms: float = 1000.0) -> PaulLog:
    """A PaulLog from ``path`` (.csv, or its stem); ValueError on a malformed file."""
    path = Path(path)
    if path.suffix != ".csv":
        path = path.with_suffix(".csv")
    if not path.is_file():
        raise ValueError(f"{path}: no such log file")
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{path}: empty file")
    header = [h.strip() for h in rows[0]]
    if header != HEADER:
        raise ValueError(f"{path}: header must be {','.join(HEADER)}, got {','.join(header)}")
    data = np.zeros((len(rows) - 1, len(HEADER)))
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(HEADER):
            raise ValueError(f"{path}: row {i} has {len(row)} columns, expected {len(HEADER)}")
        for j, v in enumerate(row):
            try:
                x = float(v)
            except ValueError:
                raise ValueError(f"{path}: row {i} column {HEADER[j]}: not a number: {v!r}") \
                    from None
            if not np.isfinite(x):
                raise ValueError(f"{path}: row {i} column {HEADER[j]}: not finite: {v!r}")
            data[i - 2, j] = x
    if len(data) < 2:
        raise ValueError(f"{path}: needs at least 2 rows, got {len(data)}")
    t = data[:, 0]
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if len(bad):
        raise ValueError(f"{path}: row {bad[0] + 3} column t_s: time does not increase")
    u = data[:, 1:4]
    out = np.argwhere(np.abs(u) > t_max_ms + 1e-6)
    if len(out):
        r, c = out[0]
        raise ValueError(f"{path}: row {r + 2} column {HEADER[1 + c]}: valve time {u[r, c]} ms "
                         f"outside [-{t_max_ms}, {t_max_ms}]")
    meta = {}
    side = path.with_suffix(".json")
    if side.is_file():
        try:
            meta = json.loads(side.read_text())
        except json.JSONDecodeError as e:
            raise ValueError(f"{side}: not valid JSON ({e})") from None
        if meta.get("format", FORMAT) != FORMAT:
            raise ValueError(f"{side}: format {meta.get('format')!r}, expected {FORMAT!r}")
        if meta.get("env", ENV_ID) != ENV_ID:
            raise ValueError(f"{side}: env {meta.get('env')!r} is not {ENV_ID}")
    meta.setdefault("env", ENV_ID)
    meta.setdefault("hold_s", float(np.median(np.diff(t))))
    meta.pop("roles", None)
    return PaulLog(t, u, {"tip": data[:, 4:7]}, meta, data[:, 7:10])


__all__ = ["load_paul_log", "HEADER"]
