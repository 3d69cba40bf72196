"""quantization: pressure-regulator resolution and dead band.

The regulator sets p_out = step * round(p / step), and nothing below deadband_bar (the preload
under which the valve stays shut). Seed 004: 8-bit regulators over 2 bar (step 0.0078 bar) with a
0.05 bar preload. The default here is a coarse 0.1 bar step as in the low-cost regulators seed 000
alludes to, so the staircase is visible above EM-tracker noise. step_bar is configuration; a fit
keeps it fixed and fits the dead band.
"""

from __future__ import annotations

import numpy as np

from .base import Effect, Param, register


@register
class Quantization(Effect):
    name = "quantization"
    params = (
        Param("step_bar", "bar", 0.1, 1e-4, 1.0, "regulator resolution", fit=False,
              grid=tuple(round(0.01 * i, 2) for i in range(1, 31))),
        Param("deadband_bar", "bar", 0.08, 0.0, 0.5, "pressure below which the regulator "
              "outputs zero", fit_start=0.02, grid=tuple(round(0.01 * i, 2) for i in range(21))),
    )
    signature_text = "residual is periodic in the command with a regulator quantum / dead band"

    @classmethod
    def signature(cls, view):
        """sin and cos of each pressure over quanta of 0.05, 0.1 and 0.2 bar, and the band
        below 0.15 bar."""
        u = view.u
        return np.column_stack(
            [f(2 * np.pi * u / q) for q in (0.05, 0.1, 0.2) for f in (np.sin, np.cos)]
            + [((u > 0) & (u < 0.15)).astype(float)])

    def on_command(self, u, t):
        step = float(self["step_bar"])
        u = np.asarray(u, float)
        q = (u / step).round() * step
        q[u < float(self["deadband_bar"])] = 0.0
        return q
