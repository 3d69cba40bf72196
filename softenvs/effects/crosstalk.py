"""crosstalk: a segment's chambers bend its neighbour, through the shared central lumen.

Pressurising segment i's chamber expands its walls into the common lumen and tubes, which puts a
bending moment on segment j. Modelled as extra coefficients of segment i's chamber tendons over
segment j's hinges: the moment on j is C_ij @ m_i, with m_i the moment on segment i and
C_ij = [[a, -b], [b, a]] (a: fraction acting in the same bending direction, b: fraction turned by
90 deg), for both directions (proximal -> distal and distal -> proximal). Seed 000 reports about
1 mm at the distal tip for 1.2 bar in one proximal chamber; the real D log shows ~1.5 mm at the
proximal tip with its own chambers at zero.
"""

from __future__ import annotations

import numpy as np

from .base import Effect, Param, register


def _c(a, b):
    return np.array([[a, -b], [b, a]])


@register
class Crosstalk(Effect):
    name = "crosstalk"
    params = (
        Param("p2d", "1", [0.10, 0.03], -1.0, 1.0,
              "(parallel, perpendicular) fraction of proximal chamber moment put on the distal "
              "segment", fit_start=[0.0, 0.0]),
        Param("d2p", "1", [0.12, -0.03], -1.0, 1.0,
              "(parallel, perpendicular) fraction of distal chamber moment put on the proximal "
              "segment", fit_start=[0.0, 0.0]),
    )

    signature_text = "each tip's residual correlates with the other segment's bending command"
    # regressed on both segments' moments, less what the same moments explain as own commands
    signature_beyond = "minus_own_commands"

    @classmethod
    def requires(cls, robot):
        return getattr(robot, "n_segments", 2) > 1

    @classmethod
    def signature(cls, view):
        """Every segment's bending moment."""
        return view.moments

    def edit_model(self, opts, robot):
        if robot.n_segments < 2:
            raise ValueError("crosstalk needs at least two segments")
        for i in range(robot.n_segments - 1):
            opts.coupling[(i, i + 1)] = _c(*self["p2d"])
            opts.coupling[(i + 1, i)] = _c(*self["d2p"])
