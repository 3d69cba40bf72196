"""creep: viscoelastic relaxation of the elastomer (a standard linear solid with two Maxwell arms).

Under a held moment the deflection of a linear viscoelastic beam is the instantaneous elastic part
plus parts that grow as 1 - exp(-t / tau). Because the quasi-static plant is linear in the chamber
moment to first order, this is applied to the chamber pressures: u_eff = (1 - a1 - a2) u + a1 x1 +
a2 x2 with x_i' = (u - x_i) / tau_i, integrated exactly between events. The real logs
(data/korn2026) keep 27 % of a step at 0.5 s, 14 % at 1 s and 7 % at 2 s, which one time constant
cannot follow; hence a fast and a slow arm.
"""

from __future__ import annotations

import math

import numpy as np

from .base import Effect, Param, register


@register
class Creep(Effect):
    name = "creep"
    params = (
        Param("fraction", "1", 0.35, 0.0, 0.95, "share of the response that follows tau_s",
              fit_start=0.2),
        Param("tau_s", "s", 0.5, 0.02, 10.0, "fast relaxation time constant", fit_start=0.5),
        Param("fraction_slow", "1", 0.10, 0.0, 0.95, "share of the response that follows "
              "tau_slow_s", fit_start=0.05),
        Param("tau_slow_s", "s", 3.0, 0.1, 60.0, "slow relaxation time constant", fit_start=3.0),
    )

    _decay = (None, None)  # (key (dt, tau_s, tau_slow_s), the arms' decay factors (2, 1))

    signature_text = "residual decays within each hold, scaled by the size of the last step"

    @classmethod
    def signature(cls, view):
        """The last moment step decaying over 0.3, 1 and 3 s since it."""
        return np.column_stack([view.step * np.exp(-view.since * view.dt / tau)[:, None]
                                for tau in (0.3, 1.0, 3.0)])

    def reset(self, rng):
        self._x = None
        self._decay = (None, None)

    def _ensure(self, u):
        if self._x is None:
            self._x = np.zeros((2, len(u)))

    def advance(self, u, dt):
        self._ensure(u)
        if dt <= 0:
            return
        x = self._x  # both arms at once: x_i <- u + (x_i - u) exp(-dt / tau_i)
        key = (dt, float(self["tau_s"]), float(self["tau_slow_s"]))
        if key != self._decay[0]:  # a log's samples share one dt: the factors are kept
            self._decay = (key, np.array([[math.exp(-dt / key[1])], [math.exp(-dt / key[2])]]))
        x -= u
        x *= self._decay[1]
        x += u

    def output(self, u):
        self._ensure(u)
        a1, a2 = float(self["fraction"]), float(self["fraction_slow"])
        if a1 + a2 > 0.99:
            a2 = 0.99 - a1
        return (1 - a1 - a2) * u + (a1 * self._x[0] + a2 * self._x[1])

    def state(self):
        return {"relaxing_pressure_bar": None if self._x is None else self._x.tolist()}
