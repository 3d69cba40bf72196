"""supply_pulsation: a softenvs plugin effect (the README's "Your own effect" example).

A compressor or a pressure regulator with a pump pulses the supply: every chamber pressure p
(bar) reaching the actuators becomes

    p_eff = p * (1 + a sin(2 pi t / period_s) + b cos(2 pi t / period_s))

with t the time since reset (s). ``a`` and ``b`` (dimensionless) set the amplitude and phase and
are fitted; ``period_s`` (s) is known from the pump and is configuration (``fit=False``). The
effect keeps time through ``advance`` (called with the time that passes, s) and applies the
factor in ``output`` (the signal-path stage of linear time-dependent effects, after the
regulator, delay and hysteresis). It brings no residual signature of its own: diagnose uses the
generic one (its own first-order response).

Load it with ``softenvs COMMAND --plugin examples/pulsation_plugin.py`` or
``softenvs.load_plugin("examples/pulsation_plugin.py")``.
"""

from __future__ import annotations

import math

from softenvs.effects import Effect, Param, register


@register
class SupplyPulsation(Effect):
    name = "supply_pulsation"
    params = (
        Param("a", "1", 0.06, -0.5, 0.5, "relative pressure pulsation in phase with sin",
              fit_start=0.0),
        Param("b", "1", 0.03, -0.5, 0.5, "relative pressure pulsation in phase with cos",
              fit_start=0.0),
        Param("period_s", "s", 4.0, 0.01, 1000.0, "pulsation period (known)", fit=False),
    )

    def reset(self, rng):
        self._t = 0.0

    def advance(self, u, dt):
        self._t += dt

    def output(self, u):
        w = 2.0 * math.pi / float(self["period_s"])
        return u * (1.0 + float(self["a"]) * math.sin(w * self._t)
                    + float(self["b"]) * math.cos(w * self._t))
