"""dynamics: the arm is not at rest when it is measured (seed 003, Fig. 7(b), Fig. 8(c)).

The nominal model is quasi-static: each measurement is the static equilibrium of the held
command. With this effect the simulator time-steps the physics instead (MuJoCo, implicitfast,
the robot's ``timestep``) from the current state through every interval it is asked to let
pass, so a measurement taken during a hold sees the swing that follows a command step, and the
arm's response depends on how fast commands change (inertia). ``damping_scale`` multiplies every
joint's damping (the nominal beta = 0.27 s gives the first swinging mode a damping ratio of
about 0.3; the default 0.25 gives about 0.08, an arm that swings for several seconds as in the
seed's 15 s steps); ``mass_scale`` multiplies the arm's link and end-cap masses (inertia of the
silicone, fluid in the chambers). Residual signature: oscillation within holds that grows with
the size and rate of command changes.
"""

from __future__ import annotations

from ....effects.base import Effect, Param, register


@register
class Dynamics(Effect):
    name = "dynamics"
    robots = ("trunk",)
    signature_text = "frames oscillate within holds after command steps"
    time_stepped = True  # TrunkSimulator time-steps the physics when an effect sets it
    params = (
        Param("damping_scale", "1", 0.25, 0.01, 1.0,
              "factor on every joint's damping (1: the nominal, quasi-statically settled arm)",
              fit_start=0.5),
        Param("mass_scale", "1", 1.0, 0.5, 3.0, "factor on the arm's masses and inertias"),
    )

    def edit_model(self, opts, robot):
        opts.damping_scale *= float(self["damping_scale"])
        opts.mass_scale *= float(self["mass_scale"])
