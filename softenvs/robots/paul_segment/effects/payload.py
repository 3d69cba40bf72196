"""payload: extra non-actuated PAUL segments (and an optional tip mass) hung below the segment."""

from __future__ import annotations

import numpy as np

from ....effects.base import Effect, Param, register


@register
class Payload(Effect):
    """The seed's load tests (section 4.3): one or two identical non-actuated segments attached
    below the actuated one, each adding 125 mm and 187 g (its soft body bends under gravity like
    the actuated one's, its connector is rigid), plus an optional point mass on the last
    connector. Hanging below a bent segment their weight pulls its tip back toward the vertical
    and stretches it along its axis, so the tip the controller was trained on moves.

    The load is a known experimental condition: a log that records it per row (PaulLog.load,
    column ``load_segments``, the seed's load tests: the same commands with 0, 1 and 2 extra
    segments) sets the count row by row (the simulator's ``set_load``), and ``segments`` is then
    not used; the nominal model (without this effect) ignores the recorded load. A log without
    the column is taken at the configuration ``segments``.

    segments: number of extra segments (0, 1 or 2; an integer, configuration, not fitted) where
    the log does not record the load. tip_mass_kg: point mass on the last connector (kg).
    """

    signature_text = "tip pulled back toward the vertical and stretched, more the more it bends"
    load_param = "segments"  # PaulSimulator.set_load rebuilds the body with the recorded count

    name = "payload"
    robots = ("paul",)
    params = (
        Param("segments", "count", 1.0, 0.0, 2.0, "extra non-actuated segments (integer)",
              fit=False, grid=(1.0, 2.0)),  # an integer configuration: a fit tries 1 and 2
        Param("tip_mass_kg", "kg", 0.0, 0.0, 0.5, "point mass on the last connector",
              fit_start=0.0),
    )

    def __init__(self, robot, **values):
        super().__init__(robot, **values)
        n = float(self.values["segments"])
        if n != np.round(n):
            raise ValueError(f"payload segments must be an integer 0, 1 or 2, got {n}")

    def edit_model(self, opts, robot) -> None:
        logged = opts.logged_segments
        opts.extra_segments = (int(logged) if logged is not None
                               else int(round(float(self["segments"]))))
        opts.tip_mass = float(self["tip_mass_kg"])
