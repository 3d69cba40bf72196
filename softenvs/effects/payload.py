"""payload: a mass carried at the distal tip (kg); seed 000 tests 5-20 g.

Added to the distal connector body in the MJCF; it increases sag along gravity in proportion to
the lever arm, more at the distal than at the proximal tip.
"""

from __future__ import annotations

import numpy as np

from .base import Effect, Param, register


@register
class Payload(Effect):
    name = "payload"
    # a tip weight trades against stiffness, lengths and the connector lever: refit them all
    refit_nominal = None
    load_param = "mass_kg"
    params = (Param("mass_kg", "kg", 0.010, 0.0, 0.2, "tip mass", fit_start=0.002),)
    signature_text = "residual along gravity that scales with the lever arm at the distal tip"
    signature_beyond = "own_commands"

    @classmethod
    def signature(cls, view):
        """The moments and their magnitudes (sag grows with the lever either way)."""
        return np.column_stack([view.moments, np.abs(view.moments)])

    def edit_model(self, opts, robot):
        opts.payload_mass += float(self["mass_kg"])
