"""stiffening: pressure-dependent bending stiffness of the morphable chambers.

Pressurised morphable chambers bulge and tension their walls, which raises the segment's lateral
stiffness (seed 000: "tune stiffness through pressurization"; seed 004: K(q) q = u). Modelled as
K = K0 * (1 + beta * sum_j p_j) over each segment's own chamber pressures (bar): the response grows
less than linearly with pressure, the same in every bending direction.
"""

from __future__ import annotations

import numpy as np

from .base import Effect, Param, register


@register
class Stiffening(Effect):
    name = "stiffening"
    params = (Param("beta_per_bar", "1/bar", [0.25], -0.3, 3.0,
                    "relative stiffness increase per bar of summed chamber pressure, per segment",
                    fit_start=[0.0]),)

    def param_shape(self, p):
        return (self.robot.n_segments,)

    def update_model(self, model, p, t, base):
        seg = base["joint_segment"]
        sums = np.array([np.sum(p[3 * s:3 * s + 3]) for s in range(self.robot.n_segments)])
        model.jnt_stiffness[:] = model.jnt_stiffness * (1.0 + self["beta_per_bar"][seg] * sums[seg])
