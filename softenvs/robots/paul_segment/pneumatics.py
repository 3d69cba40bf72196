"""Valve and bladder model of PAUL: valve opening time -> air mass -> bladder pressure.

Each bladder has an inlet valve from a regulated supply and an exhaust valve to the atmosphere.
The seed commands the *time* a valve stays open (ms), not a pressure, so the pressure a command
produces follows from the air that flows through the valve in that time:

- Valve flow (ISO 6358, isothermal at T = T0): ``q_m = C * rho0 * P_up * psi(P_dn / P_up)`` with
  ``psi(r) = 1`` for ``r <= b`` (choked) and ``sqrt(1 - ((r - b) / (1 - b))**2)`` above it.
  ``C``: sonic conductance of valve plus tubing (m^3 s^-1 Pa^-1), ``b``: critical pressure ratio,
  ``rho0`` = 1.185 kg m^-3 (ANR reference air), ``P``: absolute pressures (Pa).
- Bladder: isothermal ideal gas, ``m = P V / (R T)``, with a compliant volume
  ``V(p) = V0 + c_V p`` (p gauge): ``dm/dt = (V + P c_V) / (R T) * dP/dt``.

The pressure ODE is autonomous, so its trajectory from empty (inflation) and from full supply
pressure (exhaust) is computed once, by quadrature of ``dt = dp / (dp/dt)`` on a grid refined
toward the end points (the flow falls as ``sqrt`` of the remaining pressure difference, which is
integrable, so a bladder reaches the supply or the atmosphere in finite time). Opening a valve for
``t`` seconds at pressure ``p0`` then moves along that trajectory: ``p = P(T(p0) + t)``, exact up
to the table's interpolation (a few Pa).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

R_AIR = 287.05  # J kg^-1 K^-1, specific gas constant of dry air
RHO0 = 1.185  # kg m^-3, ISO 6358 / ANR reference density (20 C, 1 bar abs, 65 % RH)
BAR = 1e5  # Pa per bar


@dataclass(frozen=True)
class PneumaticSpec:
    """Supply, valves and bladders (identical for the three bladders).

    supply_bar: regulated supply, gauge (bar). atm_pa: ambient pressure (Pa). temperature_k: air
    temperature (K), isothermal flow. dead_volume_m3: bladder plus tubing volume at 0 bar gauge
    (m^3). compliance_m3_per_bar: volume growth of the swelling bladder per bar gauge (m^3/bar).
    inlet_conductance / exhaust_conductance: ISO 6358 sonic conductance of the inlet and exhaust
    paths (m^3 s^-1 Pa^-1). critical_ratio: ISO 6358 b (1). The values are not in the seed (it gives
    only times); they are chosen so that 1000 ms of inflation from empty, the seed's largest
    command, gives about 1.1 bar, 50 ms (its command step) about 0.1 bar, and 1000 ms of exhaust
    empties a bladder even from the supply pressure (the protocol's full deflation).
    """

    supply_bar: float = 1.5
    atm_pa: float = 101325.0
    temperature_k: float = 293.15
    dead_volume_m3: float = 2.0e-5
    compliance_m3_per_bar: float = 3.0e-5
    inlet_conductance: float = 4.0e-10
    exhaust_conductance: float = 1.1e-9
    critical_ratio: float = 0.3

    def _psi(self, r):
        b = self.critical_ratio
        r = np.clip(r, 0.0, 1.0)
        return np.where(r <= b, 1.0, np.sqrt(np.clip(1.0 - ((r - b) / (1.0 - b)) ** 2, 0.0, 1.0)))

    def dpdt(self, p_pa, inflate: bool):
        """Gauge pressure rate (Pa/s) with the inlet (inflate) or exhaust valve open."""
        p_pa = np.asarray(p_pa, float)
        P = p_pa + self.atm_pa
        Ps = self.supply_bar * BAR + self.atm_pa
        if inflate:
            qm = self.inlet_conductance * RHO0 * Ps * self._psi(P / Ps)
        else:
            qm = -self.exhaust_conductance * RHO0 * P * self._psi(self.atm_pa / P)
        cv = self.compliance_m3_per_bar / BAR
        V = self.dead_volume_m3 + cv * p_pa
        return qm * R_AIR * self.temperature_k / (V + P * cv)


@lru_cache(maxsize=32)
def _tables(spec: PneumaticSpec, n: int = 6001):
    """(t, p) of the inflation trajectory from 0 and of the exhaust trajectory from supply."""
    ps = spec.supply_bar * BAR
    s = np.linspace(0.0, 1.0, n)[:-1]  # stop one grid point short of the singular end point
    # inflation: p = ps (1 - (1 - s)^2) runs 0 -> ps, dense near ps
    p_in = ps * (1.0 - (1.0 - s) ** 2)
    dp_ds = 2.0 * ps * (1.0 - s)
    g = dp_ds / spec.dpdt(p_in, True)
    t_in = np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * np.diff(s))])
    # exhaust: p = ps (1 - s)^2 runs ps -> 0, dense near 0
    p_ex = ps * (1.0 - s) ** 2
    dp_ds = -2.0 * ps * (1.0 - s)
    g = dp_ds / spec.dpdt(p_ex, False)
    t_ex = np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * np.diff(s))])
    # close the tables at the end points, reached in finite time (sqrt-like approach)
    t_in = np.append(t_in, t_in[-1] + 2 * (t_in[-1] - t_in[-2]))
    p_in = np.append(p_in, ps)
    t_ex = np.append(t_ex, t_ex[-1] + 2 * (t_ex[-1] - t_ex[-2]))
    p_ex = np.append(p_ex, 0.0)
    return t_in, p_in, t_ex, p_ex


class ValveBank:
    """Three bladders' pressures under timed inlet/exhaust valve openings."""

    def __init__(self, spec: PneumaticSpec):
        self.spec = spec
        self.t_in, self.p_in, self.t_ex, self.p_ex = _tables(spec)
        self.p_max_pa = spec.supply_bar * BAR

    def open_for(self, p_pa: np.ndarray, seconds: np.ndarray) -> np.ndarray:
        """Pressures (Pa, gauge) after opening each bladder's valve for ``seconds`` (signed: > 0
        inlet, < 0 exhaust, 0 closed)."""
        p = np.clip(np.asarray(p_pa, float), 0.0, self.p_max_pa).copy()
        sec = np.asarray(seconds, float)
        up, dn = sec > 0, sec < 0
        if up.any():
            tau = np.interp(p[up], self.p_in, self.t_in)
            p[up] = np.interp(tau + sec[up], self.t_in, self.p_in)
        if dn.any():
            tau = np.interp(-p[dn], -self.p_ex, self.t_ex)  # p_ex decreases
            p[dn] = np.interp(tau - sec[dn], self.t_ex, self.p_ex)
        return p

    def equivalent_inflation_ms(self, p_pa: np.ndarray) -> np.ndarray:
        """Inlet time from empty that gives pressure p (ms): the seed's 'actual inflation time'
        that its state estimator predicts from the sensor voltages."""
        return 1e3 * np.interp(np.asarray(p_pa, float), self.p_in, self.t_in)
