"""Reading scissor-DTPM logs written by ``synth.ScissorLog.save``.

CSV columns ``t_s`` (s), ``u1, u2`` (servo PWM, us), ``platform_{x,y,z}_mm`` (motion capture,
mm, frame {B}: origin A1, X along A1A2, Y up; z is 0 for the planar rig), then the scalar
channels ``load_g`` (gravity sensor, g), ``theta1_enc_deg``, ``theta2_enc_deg`` (encoders, deg).
JSON sidecar of the same stem (optional): ``env`` must be ScissorDTPM-v0 when given; the rest
(units, protocol, effects, loads_g, channels) is kept as the log's meta. Errors are one-line
ValueErrors naming the file, and the row and column where there is one.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from . import kinematics as K
from .synth import ENV_ID, ScissorLog

CHANNELS = ("load_g", "theta1_enc_deg", "theta2_enc_deg")
HEADER = (["t_s", "u1", "u2"] + [f"platform_{a}_mm" for a in "xyz"] + list(CHANNELS))


def load_scissor_log(path, pwm_range=(K.PWM_MIN, K.PWM_MAX)) -> ScissorLog:
    """A ScissorLog from ``path`` (.csv, or its stem); ValueError on a malformed file."""
    path = Path(path)
    if path.suffix != ".csv":
        path = path.with_suffix(".csv")
    if not path.is_file():
        raise ValueError(f"{path}: no such log file")
    with path.open(newline="") as f:
        rows = [r for r in csv.reader(f) if r]
    if len(rows) < 2:
        raise ValueError(f"{path}: needs a header and at least 1 row")
    header = [h.strip() for h in rows[0]]
    if header != HEADER:
        raise ValueError(f"{path}: header must be {','.join(HEADER)}, got {','.join(header)}")
    meta = {}
    side = path.with_suffix(".json")
    if side.is_file():
        try:
            meta = json.loads(side.read_text())
        except json.JSONDecodeError as e:
            raise ValueError(f"{side}: not valid JSON ({e})") from None
        if not isinstance(meta, dict):
            raise ValueError(f"{side}: must hold a JSON object")
        if meta.get("env", ENV_ID) != ENV_ID:
            raise ValueError(f"{side}: env {meta.get('env')!r} is not {ENV_ID}")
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
    t = data[:, 0]
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if len(bad):
        raise ValueError(f"{path}: row {bad[0] + 3} column t_s: time does not increase")
    u = data[:, 1:3]
    lo, hi = pwm_range
    out = np.argwhere((u < lo - 1e-6) | (u > hi + 1e-6))
    if len(out):
        r, c = out[0]
        raise ValueError(f"{path}: row {r + 2} column u{c + 1}: PWM {u[r, c]} us outside "
                         f"[{lo}, {hi}]")
    meta.pop("roles", None)
    meta.pop("format", None)
    meta.setdefault("env", ENV_ID)
    channels = {n: data[:, 6 + k].copy() for k, n in enumerate(CHANNELS)}
    return ScissorLog(t, u, {"platform": data[:, 3:6].copy()}, meta, channels=channels)


__all__ = ["load_scissor_log", "HEADER", "CHANNELS"]
