"""Nominal parameters of the fiber-reinforced 3-chamber module of seed 004, as a flagship RobotSpec.

Seed 004 (Mak et al., "Adaptive control of a soft pneumatic actuator using experimental
characterization data") is one soft module, so it is built with the flagship's pneumatic machinery
(softenvs/robots/pneumatic/spec.py): one SegmentSpec discretised into rigid links with bending
hinges, each chamber a fixed tendon over the hinges driven by a motor whose ctrl is the chamber
pressure in bar. What differs, with the seed's source for each value:

* **Chamber geometry.** Three arc-shaped chambers in a 12 mm module (Section 2.1, Figure 1A).
  Their single-chamber bending planes are phi_sep = 132 deg apart (measured, eq. 8), not 120 deg:
  ``SegmentSpec.chamber_offsets = (0, +12, -12) deg``. ``chamber_angle0 = -90 deg`` puts chamber 1
  on -y, so it bends towards +y, the frame of ``kinematics.py`` (bending planes at phi = 90 deg,
  90 deg + phi_sep, 90 deg - phi_sep). This is nominal geometry; ``asymmetry`` adds deviations.
* **Pressure range.** 0 to 0.4 bar (``P_MAX_BAR``): the seed characterises and operates the module up
  to 0.4 bar including the 0.05 bar preload (Section 5.2; Table 3's "full-scale range" is 0.35 bar
  above the preload). The regulators' 2 bar full scale only sets their resolution (quantization).
* **Stiffness.** EI is chosen so that chamber 1 alone at 0.4 bar bends the tip by 92.3 deg
  (Section 5.2) with the linear nominal model, gravity included. It is an effective stiffness of
  the silicone (EcoFlex 00-50) with its compressed braided sleeve: the textbook E I of a 12 mm
  silicone rod is about ten times larger, but the fibre sleeve, not the elastomer, sets how far the
  module bends. K(q) q = u (eq. 12) is the linear spring here; the ``stiffening`` effect adds the
  seed's K(q) (Table 2, ``seed_secant_stiffness``), normalised to 1 at that calibration point.
* **Size and mass.** Outer diameter 12 mm; the paper gives no lengths (l_foot, l_body, l_cap are
  symbols only), so body 25 mm, foot (base piece) 5 mm, cap with the EM sensor 6 mm are assumptions.
  With the chamber area 25 mm^2 (one third of the annulus between the lumen and the sleeve, less
  the walls) and moment arm 3.5 mm, the blocked lateral tip force at 0.4 bar is about 0.2 N, the
  same order as the measured 0.33 +- 0.03 N (Section 4.2). Total moving mass 4.4 g (Section 3.2):
  3.4 g of body, 1.0 g of cap and sensor.
* **Mounting.** The module axis is vertical (the paper's phase angle phi is "around the vertical
  axis"); the figures that show the setup are not in the text, so hanging tip-down from the
  endoscope holder is an assumption (``mount_pitch = -90 deg``). Gravity then straightens the
  module a little, as the seed's "G(q) is small" (4.4 g) allows.

Units: SI (m, kg, N m^2, rad) except pressures (bar), as in the flagship.
"""

from __future__ import annotations

import math

import numpy as np

from ..pneumatic.spec import RobotSpec, SegmentSpec

P_MAX_BAR = 0.4
"""Top of the operating pressure range, preload included (bar), seed 004 Section 5.2."""
PRELOAD_BAR = 0.05
"""Preload of every chamber during characterisation (bar), seed 004 Section 4.1."""
REGULATOR_FULL_SCALE_BAR = 2.0
"""Full scale of the Festo VEAB regulators (bar), seed 004 Section 6.2."""
REGULATOR_BITS = 8
"""Regulator resolution (bits), seed 004 Section 6.2."""
PHI_SEP_DEG = 132.0
"""Measured separation of the single-chamber bending planes (deg), seed 004 eq. (8)."""
MAX_BEND_DEG = (92.3, 90.4, 79.5)
"""Single-chamber tip bending at 0.4 bar (deg), seed 004 Section 5.2."""
TWO_CHAMBER_BEND_DEG = (86.2, 78.9, 67.9)
"""Two-chamber vertices of the workspace at 0.4 bar (deg), seed 004 Section 5.2 (pairs not named)."""
H_Q_PERCENT = (3.82, 6.70, 2.63)
"""Mean hysteresis of the single-chamber characterisation curves (%), seed 004 eq. (11)."""
BLOCKED_FORCE_N = 0.33
"""Maximum lateral force, single chamber at 0.4 bar, straight (N), seed 004 Section 4.2."""
MASS_KG = 4.4e-3
"""Actuator mass (kg), seed 004 Section 3.2."""

# Table 2: u_i = f_i(q_i), q in deg, u in bar above the preload (a_6 ... a_0)
POLY_Q_TO_U = np.array([
    [-1.6818e-11, 5.3430e-9, -6.5165e-7, 3.86211e-5, -1.1355e-3, 1.6907e-2, 0.0],
    [-1.7137e-11, 5.2358e-9, -6.1841e-7, 3.5821e-5, -1.0416e-3, 1.6010e-2, 0.0],
    [-4.5337e-11, 1.1869e-8, -1.2014e-6, 5.9594e-5, -1.4941e-3, 2.0035e-2, 0.0],
])
"""Seed 004 Table 2: sixth-order fits u_i = f_i(q_i) (q_i in deg, u_i in bar above the preload)."""

BODY_LENGTH = 0.025  # m, assumption (module docstring)
FOOT_LENGTH = 0.005  # m, assumption
CAP_LENGTH = 0.006  # m, assumption: end cap with the EM sensor
CHAMBER_AREA = 2.5e-5  # m^2
MOMENT_ARM = 3.5e-3  # m
EI = 5.09e-5  # N m^2: chamber 1 at 0.4 bar bends 92.3 deg, gravity included (test_fiber_spa_physics)


def seed_curve_q_deg(chamber: int, p_bar) -> np.ndarray:
    """The seed's single-chamber characterisation q_i (deg) at absolute pressure p (bar).

    Inverts Table 2's f_i on its monotone range (0 to the chamber's maximum bend), with
    u = p - PRELOAD_BAR; pressures at or below the preload give 0."""
    q = np.linspace(0.0, MAX_BEND_DEG[chamber], 2001)
    u = np.polyval(POLY_Q_TO_U[chamber], q)
    u = np.maximum.accumulate(u)  # chamber 3's fit turns down just past its 79.5 deg maximum
    return np.interp(np.asarray(p_bar, float) - PRELOAD_BAR, u, q, left=0.0)


def seed_secant_stiffness(chamber: int = 0, n: int = 15) -> tuple[float, list[float]]:
    """Table 2's K(q) q = u as a secant stiffness over the pressure above the preload.

    Returns (top, r): r[k] = K(q(u_k)) / K(q_max) at u_k = k top / (n - 1), top = P_MAX_BAR -
    PRELOAD_BAR (0.35 bar), with K(q) = f_i(q) / q (its limit a_1 at q = 0) and q(u) the curve's
    inverse (seed_curve_q_deg): the ``stiffening`` shape that makes the nominal module (EI
    calibrated at q_max) bend along the seed's curve. Chamber 1's curve is 4.4x stiffer near
    straight than at 92.3 deg, softest (0.83x) around 70 deg."""
    top = P_MAX_BAR - PRELOAD_BAR
    u = np.linspace(0.0, top, n)
    q = seed_curve_q_deg(chamber, u + PRELOAD_BAR)
    a1 = POLY_Q_TO_U[chamber][-2]
    k = np.where(q > 1e-9, u / np.maximum(q, 1e-9), a1)
    k_ref = top / seed_curve_q_deg(chamber, P_MAX_BAR)
    return float(top), [round(float(v), 4) for v in k / k_ref]


def fiber_spa_robot(n_links: int = 5) -> RobotSpec:
    """The nominal FiberSPA module (one segment, three chambers), module docstring for sources."""
    seg = SegmentSpec(length=BODY_LENGTH, EI=EI, chamber_area=CHAMBER_AREA,
                      moment_arm=MOMENT_ARM, mass=3.4e-3, chamber_angle0=-math.pi / 2,
                      damping=2.0e-4, radius=0.006,
                      chamber_offsets=(0.0, math.radians(PHI_SEP_DEG - 120.0),
                                       -math.radians(PHI_SEP_DEG - 120.0)))
    return RobotSpec(segments=(seg,), base_length=FOOT_LENGTH, connector_length=CAP_LENGTH,
                     connector_mass=1.0e-3, n_links=int(n_links), mount_roll=0.0,
                     mount_pitch=-math.pi / 2, p_max=P_MAX_BAR, timestep=5e-4, name="fiber_spa")


def _gains() -> list[float]:
    return [round(m / MAX_BEND_DEG[0], 4) for m in MAX_BEND_DEG]


EFFECT_DEFAULTS: dict[str, dict] = {
    # chamber 1 is the nominal; chambers 2, 3 bend 90.4 and 79.5 deg instead of 92.3 deg
    "asymmetry": {"gain": _gains(), "angle_deg": [0.0, 0.0, 0.0]},
    # chamber-wall (EcoFlex) Prandtl-Ishlinskii plays: one width for the segment and a relative
    # width per chamber, set to give the seed's h_q of 3.82, 6.70, 2.63 % (measured 3.80, 6.58,
    # 2.68 % by tests/robots/test_fiber_spa_physics.py's sweep)
    "hysteresis": {"width_bar": [0.0], "chamber_width_bar": [0.0135], "chamber_share": [1.0],
                   "chamber_width_scale": [0.82, 1.545, 0.606]},
    # 8-bit regulators over 2 bar, nothing below the 0.05 bar preload
    "quantization": {"step_bar": REGULATOR_FULL_SCALE_BAR / 2 ** REGULATOR_BITS,
                     "deadband_bar": PRELOAD_BAR},
    # Table 2's K(q) q = u as a secant stiffness over the pressure above the preload, 1 at the
    # 0.35 bar where EI is calibrated (92.3 deg); beta (a linear correction about that point,
    # fitted by the loop) is 0 for the seed's own curve
    "stiffening": {"beta_per_bar": [0.0], "preload_bar": PRELOAD_BAR,
                   "ref_bar": P_MAX_BAR - PRELOAD_BAR,
                   "shape_top_bar": seed_secant_stiffness()[0],
                   "shape_rel": seed_secant_stiffness()[1]},
}
"""Seed-004 values of the effects the FiberSPA env applies when an effect is named without
parameters (user parameters override them key by key)."""

__all__ = ["fiber_spa_robot", "EFFECT_DEFAULTS", "seed_curve_q_deg", "P_MAX_BAR", "PRELOAD_BAR",
           "MAX_BEND_DEG", "H_Q_PERCENT", "seed_secant_stiffness", "PHI_SEP_DEG", "POLY_Q_TO_U"]
