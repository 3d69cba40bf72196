"""quantization: the servos' 12-bit magnetic encoders (seed 002, Section III-A: 4096 positions).

An encoder of ``bits`` bits over a turn resolves q = 2 pi / 2^bits rad (0.088 deg at 12 bit, the
seed's "theoretical accuracy of the motor"). Two consequences, both here:

* the servo can only hold its shaft where the count equals the target's count: the commanded
  angle (eq. (8), 0.1 deg per PWM unit) is rounded to the nearest count, so neighbouring PWM
  commands land on the same or the next count (a staircase of up to q/2 = 0.044 deg, about
  0.6 mm at the platform when folded);
* the encoder angles in the observation are the count times q.

``bits`` is configuration (not fitted). Residual signature: a staircase periodic in the command
with the count's period.
"""

from __future__ import annotations

import numpy as np

from ....effects.base import Effect, Param, register


@register
class Quantization(Effect):
    name = "quantization"
    robots = ("dtpm",)
    signature_text = ("staircase in the platform position and encoder readings on the 12-bit "
                      "count grid")
    params = (Param("bits", "bit", 12, 6, 20, "encoder resolution per turn", fit=False),)

    @property
    def step_rad(self) -> float:
        return 2.0 * np.pi / 2.0 ** round(float(self["bits"]))

    def on_command(self, u, t):
        """Servo target angles (rad) -> the nearest encoder count's angle."""
        q = self.step_rad
        return np.round(np.asarray(u, float) / q) * q

    def encoder(self, theta):
        """Encoder reading (rad) of shaft angles theta (rad): floor to the count."""
        q = self.step_rad
        return np.floor(np.asarray(theta, float) / q + 1e-9) * q
