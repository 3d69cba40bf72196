"""drift: slow softening of the elastomer over an experiment (fatigue, temperature, leakage).

The hinge stiffness falls as K(t) = K0 / (1 + s * t / 3600) with t the time since reset, so the
compliance grows linearly with elapsed time. The residual then trends with time (more sag, larger
bending for the same command) rather than with the command itself. Seed 000 Fig. 9 follows the
response over 40 test rounds.
"""

from __future__ import annotations

import numpy as np

from .base import HOOK_STAGES, Effect, Param, register


@register
class Drift(Effect):
    name = "drift"
    params = (Param("softening_per_hour", "1/h", 0.3, -0.5, 5.0,
                    "fractional growth of compliance per hour", fit_start=0.0),)
    # after stiffening: the softening scales whatever stiffness the pressure has set
    stage = HOOK_STAGES["update_model"] + 1
    signature_text = "residual trends with elapsed time rather than with the command"

    @classmethod
    def signature(cls, view):
        """Elapsed time, alone and times each bending moment."""
        return np.column_stack([view.t, view.t[:, None] * view.moments])

    def update_model(self, model, p, t, base):
        k = model.jnt_stiffness  # a view: divided in place
        k /= 1.0 + float(self["softening_per_hour"]) * t / 3600.0
