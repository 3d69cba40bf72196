"""clearance: joint play between each servo and the link it drives, with direction memory.

Seed 002: 44 joints with clearances "which are necessary and cannot be eliminated". Their play is
lumped, per limb, into a dead zone of width ``play_rad`` between the servo horn and the first
link (a play hinge bounded by joint limits in the MJCF), with the dry friction ``friction_Nm`` of
the mechanism's joints reflected to that hinge. The effect owns the play angle delta (link minus
horn, in [-play/2, +play/2]) as its state:

* the horn's faces drag the link: delta_new = clip(delta + horn_prev - horn_new, -play/2, play/2)
  (a play/backlash operator on the link angle: direction memory);
* the static solve holds the link there and returns the torque the play must transmit; where it
  exceeds the friction, the link slips onto the face the load pushes it to (delta = -+play/2).

So where the load torque is below the friction (deployed, light loads) the error depends on the
direction the servo last moved; where it is above (folded, heavy loads) the link rests on its
loaded face and the play adds a sag of (n l0 / 2) cos(theta) play/2 per servo along -Y. In
dynamic mode MuJoCo's joint limits and frictionloss do the same natively and the state is read
back from the play hinge. Default play 0.04 rad (2.3 deg: gear backlash plus the joints' radial
clearances reflected to the servo), friction 2.5 N m (the load torque per servo is about
1.7 N m deployed and 4 N m folded without payload: memory where deployed and light). Residual
signature: jumps when the direction of motion reverses, with a dead zone. Identification: on
the loaded face the play is a horn offset; only the direction memory tells it apart (synth
approach="bidirectional" shows it), and which rows stick depends on ``friction_Nm`` as a
threshold, so a log's cost is piecewise constant in it: it is a switch parameter
(``Param.switch``), searched by the loop between the torques the play held in a replay
(``switch_values``: |hold| of every slip check, N m) before least squares fits the play; the log
only brackets it between two such torques.
"""

from __future__ import annotations

import numpy as np

from ....effects.base import Effect, Param, register


@register
class Clearance(Effect):
    name = "clearance"
    robots = ("dtpm",)
    signature_text = ("platform jumps where the servos reverse, sag along -Y growing with the"
                      " lever cos(theta)")
    params = (
        Param("play_rad", "rad", 0.04, 1e-4, 0.2, "dead-zone width at each servo", fit_start=0.01),
        Param("friction_Nm", "N m", 2.5, 0.0, 20.0, "dry friction the play must overcome",
              fit_start=1.0, switch=True),
    )

    def edit_model(self, opts, robot):
        opts.play_rad = float(self["play_rad"])
        opts.play_friction = float(self["friction_Nm"])

    def reset(self, rng):
        self.delta = np.zeros(2)
        self.horn = None
        self._held: list[np.ndarray] = []  # |torque| the play held at each slip check (N m)

    def candidate(self, horn_new: np.ndarray) -> np.ndarray:
        """Play angles after the horns move to horn_new (rad), before the friction check."""
        half = 0.5 * float(self["play_rad"])
        if self.horn is None:
            return self.delta.copy()
        return np.clip(self.delta + self.horn - horn_new, -half, half)

    def slip(self, delta: np.ndarray, hold: np.ndarray) -> np.ndarray:
        """Where the torque the play must hold (N m, from the static solve) beats the friction,
        the link slides onto the face the load pushes it toward (the load acts as -hold)."""
        half = 0.5 * float(self["play_rad"])
        self._held.append(np.abs(np.asarray(hold, float)))
        out = delta.copy()
        slide = np.abs(hold) > float(self["friction_Nm"])
        out[slide] = -np.sign(hold[slide]) * half
        return out

    def commit(self, horn: np.ndarray, delta: np.ndarray) -> None:
        self.horn = np.array(horn, float)
        self.delta = np.array(delta, float)

    def state(self):
        return {"play_rad": self.delta.tolist()}

    def switch_values(self):
        """friction_Nm is compared with |hold| of every slip check (N m, both servos)."""
        return {"friction_Nm": np.concatenate(self._held) if self._held else np.zeros(0)}
