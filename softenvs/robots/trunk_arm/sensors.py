"""Kirigami piezoresistive strips of seed 003 and their voltage-divider read-out.

Each strip is bonded over one actuator and spans its segment; the simulator gives its length l
(m, a spatial tendon through sites on the segment's surface). Its strain is e = l / l_rest - 1.

Nominal sensor (always on, fitted): a linear piezoresistor R_s = R0 (1 + G e), G the gauge
factor of the strip's kirigami cut (circle, 45/-45, 1D, 0/90 over actuators 1-4; the same cut
sits over the same actuator in every segment, Section II-A). The read-out is the seed's voltage
divider V = Vcc R2 / (R_s + R2) with Vcc = 9 V and R2 = 7.5 MOhm (Section III-B), so V falls as
R_s rises (stretch) and rises when a strip is compressed (the opposing actuator inflated).

The paper gives the volume resistivity (5 Ohm cm) but not the strips' resistance; a 7.5 MOhm
divider resistor is most sensitive at R_s = R2, so R0 is taken in the MOhm range (the kirigami
cut makes a long, narrow conduction path). R0, G: plausible values, fitted, not from the paper.
What the seed's Fig. 6(b) shows beyond this (non-monotonic, hysteretic, relaxing response) is
the ``sensor_nonlinearity`` effect (``effects/sensor_nonlinearity.py``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

VCC = 9.0  # V, divider supply (seed 003, Section III-B)
R2 = 7.5e6  # Ohm, divider resistor (seed 003)


@dataclass
class SensorSpec:
    """Nominal strip model. R0_ohm (4,): unstrained resistance per cut design (Ohm). gauge (4,):
    gauge factor dR/R0 per unit strain (1). noise_V: std of the DAQ voltage noise (V)."""

    R0_ohm: np.ndarray = field(default_factory=lambda: np.array([4.0e6, 6.0e6, 3.0e6, 5.0e6]))
    gauge: np.ndarray = field(default_factory=lambda: np.array([2.0, 1.2, 3.0, 0.8]))
    noise_V: float = 2e-3

    def per_strip(self, n_segments: int) -> tuple[np.ndarray, np.ndarray]:
        """(R0, G) repeated for every segment: arrays of shape (4 n_segments,)."""
        return np.tile(self.R0_ohm, n_segments), np.tile(self.gauge, n_segments)


def divider_voltage(R_s) -> np.ndarray:
    """Output voltage (V) of the divider for strip resistances R_s (Ohm)."""
    R_s = np.asarray(R_s, dtype=float)
    return VCC * R2 / (R_s + R2)


def resistance_from_voltage(V) -> np.ndarray:
    """Inverse of ``divider_voltage``: strip resistance (Ohm) from the divider voltage (V)."""
    V = np.asarray(V, dtype=float)
    return R2 * (VCC - V) / V
