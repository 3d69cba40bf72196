"""sensor_nonlinearity: non-monotonic, hysteretic, relaxing kirigami strips (seed 003, Fig. 6(b),
Fig. 7(a)).

The nominal strip is a linear piezoresistor R = R0 (1 + G e) of its strain e (``sensors.py``).
Seed 003 shows three departures, all in sensor space (the pose is unaffected):

* non-monotonic: when the actuator under a strip is inflated, V first falls (R rises) and turns
  back up at 80-100 kPa: beyond a strain the carbon-black network's resistivity falls faster than
  the strip lengthens (negative piezoresistivity, the seed's ref. [25]). Modelled as
  R = R0 (1 + G (e_h - e_h^2 / (2 e_pk))), whose resistance peaks at the strain ``peak_strain``
  (per kirigami cut) and which stays monotonic in compression;
* hysteretic: the strain reaching that law is e_h = (1 - a) e + a y, y a play (backlash) operator
  of half-width ``hysteresis_strain`` on e, a = ``hysteresis_share``: loading and unloading
  branches differ by a rate-independent band (the seed's inflation vs. deflation markers);
* relaxing: a share ``relax_fraction`` of the resistance change relaxes with time constant
  ``relax_tau_s`` (a standard linear solid in resistance): after a step the signal keeps moving
  while the arm is at rest (Fig. 7(a), "their evolution when the robot is at rest").

Parameters are per kirigami cut (circle, 45/-45, 1D, 0/90, over actuators 1-4), shared by the
three segments. Residual signature: residual in V, not in pose; loops between V and the pose.
"""

from __future__ import annotations


import numpy as np

from ....effects.base import Effect, Param, register


@register
class SensorNonlinearity(Effect):
    name = "sensor_nonlinearity"
    robots = ("trunk",)
    signature_text = ("residual in the strip voltages, not in the frames (non-monotonic, "
                      "hysteretic, relaxing strips)")
    params = (
        Param("peak_strain", "1", [0.16, 0.18, 0.15, 0.20], 0.02, 2.0,
              "strain at which the strip's resistance peaks, per cut design", fit_start=[1.0]),
        Param("hysteresis_strain", "1", [0.02], 0.0, 0.1,
              "half-width of the strain play, per cut design", fit_start=[0.002]),
        Param("hysteresis_share", "1", [0.8], 0.0, 1.0,
              "share of the strain that goes through the play, per cut design"),
        Param("relax_fraction", "1", [0.3], 0.0, 0.9,
              "share of a resistance change that relaxes away, per cut design", fit_start=[0.05]),
        Param("relax_tau_s", "s", [4.0], 0.05, 100.0, "relaxation time constant, per cut design"),
    )

    def param_shape(self, p):
        return (4,)

    def reset(self, rng):
        self._y = None  # play outputs (n_strips,), strain
        self._x = None  # relaxing part of dR/R0 (n_strips,)

    def response(self, e: np.ndarray, gauge: np.ndarray, dt: float) -> np.ndarray:
        """dR/R0 (n_strips,) for strains e held over the last dt seconds (s).

        The first call after reset starts from rest at e (play centred, relaxation settled)."""
        n = len(e)
        rep = n // 4
        w = np.tile(self["hysteresis_strain"], rep)
        a = np.tile(self["hysteresis_share"], rep)
        pk = np.tile(self["peak_strain"], rep)
        beta = np.tile(self["relax_fraction"], rep)
        tau = np.tile(self["relax_tau_s"], rep)
        if self._y is None:
            self._y = e.copy()
        self._y = np.clip(self._y, e - w, e + w)
        eh = (1.0 - a) * e + a * self._y
        f = gauge * (eh - eh * eh / (2.0 * pk))
        target = -beta * f
        if self._x is None:
            self._x = target
        else:
            k = np.exp(-max(dt, 0.0) / tau)
            self._x = self._x * k + target * (1.0 - k)
        return f + self._x

    def state(self):
        if self._y is None:
            return {}
        return {"play_strain": self._y.tolist(), "relaxing_dR_over_R0": self._x.tolist()}


