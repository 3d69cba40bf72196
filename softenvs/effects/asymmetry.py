"""asymmetry: chambers that differ (gains from wall thickness, angles from fabrication).

Each chamber's area is scaled by its gain and its direction rotated by its angle offset (deg),
by editing the chamber tendons and gears of the MJCF. Seed 004 measures maximum single-chamber
bending of 92.3, 90.4 and 79.5 deg and a chamber separation of 132 deg instead of 120 deg. Chamber
1 of each segment is the reference: a fit leaves its gain and angle to the nominal gain and the
mounting roll, which are not separable from them.
"""

from __future__ import annotations

import numpy as np

from .base import Effect, Param, register


@register
class Asymmetry(Effect):
    name = "asymmetry"
    params = (
        Param("gain", "1", [1.0, 1.15, 0.85], 0.3, 2.0, "area multiplier of each chamber",
              fit_start=[1.0, 1.0, 1.0]),
        Param("angle_deg", "deg", [0.0, 12.0, -8.0], -45.0, 45.0,
              "rotation of each chamber about the segment axis", fit_start=[0.0, 0.0, 0.0]),
    )

    signature_text = "residual depends on which chamber is active"
    signature_beyond = "own_commands"

    @classmethod
    def signature(cls, view):
        """Each chamber's pressure on its own."""
        return view.u

    def param_shape(self, p):
        return (self.robot.n_chambers,)

    def edit_model(self, opts, robot):
        opts.chamber_gain = opts.chamber_gain * self["gain"]
        opts.chamber_angle_offset = opts.chamber_angle_offset + np.deg2rad(self["angle_deg"])
