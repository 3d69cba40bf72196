"""delay: transport / valve delay between a command and the chambers (s).

A command sent at t reaches the chambers at t + delay_s; a sample taken at t sees the commands sent
up to t - delay_s. The real logs (data/korn2026) show about one 0.5 s sample: the first sample
after a change still shows the previous pose.
"""

from __future__ import annotations

from .base import Effect, Param, register


@register
class Delay(Effect):
    name = "delay"
    params = (Param("delay_s", "s", 0.5, 0.0, 5.0, "transport delay", fit_start=0.25),)

    def delay_s(self):
        return float(self["delay_s"])
