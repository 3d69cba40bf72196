"""compliance: the scissor links bend under load (seed 002: "long span and low stiffness").

Each 2*l0 scissor link becomes two rigid halves joined at its midpoint pin by a flex hinge of
stiffness 3 EI / (2 l0) N m/rad: a link pinned at its middle and loaded at both ends bends as two
cantilevers of length l0 (end deflection F l0^3 / (3 EI) each), and the flex hinge reproduces
their relative kink. ``EI_Nm2`` is the in-plane bending stiffness of one link. The static solve
then balances the links' bending against gravity and the payload, so the platform sags most
where the scissors are folded (small theta: the links lie flat, the vertical load bends them
with the longest lever) and with the load, as in seed 002 Fig. 3(c)-(d).

Default 12 N m^2 (e.g. an aluminium strip of about 20 x 1.5 mm on edge, or a printed link): with
``clearance`` on it puts the Y error at the folded end under 300 g near the seed's ~110 mm.
Residual signature: grows with load and toward low-manipulability (folded) configurations.
"""

from __future__ import annotations

from ....effects.base import Effect, Param, register


@register
class Compliance(Effect):
    name = "compliance"
    robots = ("dtpm",)
    signature_text = ("platform sag along -Y growing toward folded configurations and with "
                      "load")
    params = (Param("EI_Nm2", "N m^2", 12.0, 0.5, 1e4,
                    "in-plane bending stiffness of one scissor link", fit_start=50.0),)

    def edit_model(self, opts, robot):
        opts.flex_EI = float(self["EI_Nm2"])
