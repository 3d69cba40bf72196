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
    params = (Param("delay_s", "s", 0.5, 0.0, 5.0, "transport delay", fit_start=0.25,
                    grid=tuple(round(0.05 * i, 2) for i in range(21))),)
    signature_text = ("residual is concentrated on the first sample after a change and looks "
                      "like the previous command's response")

    @classmethod
    def signature(cls, view):
        """The moment step on the first sample after each change, zero elsewhere."""
        return view.step * (view.since == 0)[:, None]

    def delay_s(self):
        return float(self["delay_s"])
