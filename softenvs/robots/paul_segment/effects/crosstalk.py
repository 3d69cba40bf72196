"""crosstalk: a swelling bladder stretches the cords over the other two bladders."""

from __future__ import annotations

import numpy as np

from ....effects.base import Effect, Param, register


@register
class SensorCrosstalk(Effect):
    """Seed 001, section 3.1: "the swelling of any of the bladders had repercussions on the
    measurements of the segments associated with the other two, as the deformations it introduced
    had an effect on the entire segment, not just locally". The nominal model already couples
    the sensors through the bending (a cord 120 deg from the inflated bladder is compressed by
    the bend); this effect adds the local bulge: bladder i's wall swelling lengthens every other
    cord j by ``gain * p_i`` of strain (p_i gauge pressure in bar), linear in the pressure as the
    bladder's volume growth is (softenvs.robots.paul_segment.pneumatics).

    gain: strain added to each of the other two cords per bar in a bladder (1/bar).
    """

    name = "crosstalk"
    robots = ("paul",)
    signature_text = "each cord's voltage depends on the other bladders' pressures"
    params = (Param("gain", "1/bar", 0.03, -0.2, 0.2,
                    "cord strain per bar of each other bladder", fit_start=0.0),)

    def sensor_strain(self, strain: np.ndarray, p_bar: np.ndarray) -> np.ndarray:
        p = np.asarray(p_bar, float)
        return strain + float(self["gain"]) * (p.sum() - p)
