"""Reading scissor-DTPM logs written by ``ScissorLog.save`` (below).

CSV columns ``t_s`` (s), ``u1, u2`` (servo PWM, us), ``platform_{x,y,z}_mm`` (motion capture,
mm, frame {B}: origin A1, X along A1A2, Y up; z is 0 for the planar rig), then the scalar
channels ``load_g`` (gravity sensor, g), ``theta1_enc_deg``, ``theta2_enc_deg`` (encoders, deg).
JSON sidecar of the same stem (optional): ``env`` must be ScissorDTPM-v0 when given; the rest
(units, protocol, effects, loads_g, channels) is kept as the log's meta. Errors are one-line
ValueErrors naming the file, and the row and column where there is one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...logs import Log, check_command_range, read_robot_csv
from . import kinematics as K

ENV_ID = "ScissorDTPM-v0"


@dataclass
class ScissorLog(Log):
    """A Log whose commands are PWM (us), with the scalar channels of the rig."""

    channels: dict[str, np.ndarray] = field(default_factory=dict)

    def save(self, path) -> Path:
        """CSV: t_s, u1, u2 (us), platform_{x,y,z}_mm, then the channels; JSON sidecar (both
        atomically, the CSV at exactly ``path``)."""
        return super().save(path)

    def _table(self):
        header, rows = super()._table()
        names = list(self.channels)
        return header + names, np.column_stack([rows] + [self.channels[n] for n in names])

    def _sidecar(self) -> dict:
        return {**super()._sidecar(), "units": dict(self.meta.get("units", {})),
                "channels": list(self.channels)}


CHANNELS = ("load_g", "theta1_enc_deg", "theta2_enc_deg")
HEADER = (["t_s", "u1", "u2"] + [f"platform_{a}_mm" for a in "xyz"] + list(CHANNELS))


def load_scissor_log(path, pwm_range=(K.PWM_MIN, K.PWM_MAX), period: float | None = None
                     ) -> ScissorLog:
    """A ScissorLog from ``path`` (.csv, or its stem); ValueError on a malformed file.
    pwm_range: the (lo, hi) us checked; None leaves it to the caller (softenvs.logcheck).
    period: sampling period (s) replacing ``t_s`` by ``index * period`` (read_robot_csv)."""
    path, data, meta = read_robot_csv(path, HEADER, ENV_ID, min_rows=1, period=period)
    t, u = data[:, 0], data[:, 1:3]
    if pwm_range is not None:
        check_command_range(path, u, pwm_range[0], pwm_range[1], "PWM", "us")
    meta.pop("roles", None)
    meta.pop("format", None)
    channels = {n: data[:, 6 + k].copy() for k, n in enumerate(CHANNELS)}
    return ScissorLog(t, u, {"platform": data[:, 3:6].copy()}, meta, channels=channels)


__all__ = ["load_scissor_log", "HEADER", "CHANNELS"]
