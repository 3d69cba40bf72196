"""drift: the trunk's silicone softens over an experiment (fatigue, temperature, slow leakage).

Every joint stiffness of the arm (bending hinges and axial slides) falls as
K(t) = K0 / (1 + s t / 3600), t the time since reset (s), so its compliance grows linearly with
elapsed time at ``softening_per_hour`` = s (1/h). The same command then bends and stretches the
arm further late in a log than early: the residual trends with elapsed time, not with the
command. Elastomer arms like seed 003's are exercised for hours; 0.3/h is a strong but plausible
rate (the flagship's default, softenvs.effects.drift). Through ``update_model``, which the
trunk's simulator (the flagship's Simulator) calls before every solve and time step.
"""

from __future__ import annotations

from ....effects.base import Effect, Param, register


@register
class TrunkDrift(Effect):
    name = "drift"
    robots = ("trunk",)
    signature_text = "residual trends with elapsed time rather than with the command"
    params = (Param("softening_per_hour", "1/h", 0.3, -0.5, 5.0,
                    "fractional growth of the arm's compliance per hour", fit_start=0.0),)

    def update_model(self, model, p, t, base):
        model.jnt_stiffness[:] = model.jnt_stiffness / (
            1.0 + float(self["softening_per_hour"]) * t / 3600.0)
