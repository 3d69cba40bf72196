"""payload: the mass carried on the gravity sensor at the platform's middle (seed 002: 0-350 g).

Seed 002 builds its data set under loads M in {0, 50, 100, 150, 200, 300} g and tracks with 250 g;
the gravity sensor (AR-DN332, 0-350 g) reports it and the learned kinematics take it as a
feature. Here a body of ``mass_kg`` sits on the sensor (a MuJoCo force sensor between it and the
platform); its weight loads every link and servo, so with ``compliance`` or ``clearance`` on the
platform sags more under load, most where the mechanism is folded (Fig. 3(d)). Alone, on the
rigid nominal model, it only adds the servos' droop (kp = 2e4 N m/rad: well under a millimetre).
Residual signature: along gravity (-Y), changes with the load, scales with the lever cos(theta).
"""

from __future__ import annotations

from ....effects.base import Effect, Param, register


@register
class Payload(Effect):
    name = "payload"
    robots = ("dtpm",)
    signature_text = "the gravity sensor reads a load; sag grows with it"
    load_param = "mass_kg"  # the protocol's load blocks set it (synth, loop)
    params = (Param("mass_kg", "kg", 0.15, 0.0, 0.35, "mass on the gravity sensor",
                    fit_start=0.05),)

    def edit_model(self, opts, robot):
        opts.payload_mass += float(self["mass_kg"])
