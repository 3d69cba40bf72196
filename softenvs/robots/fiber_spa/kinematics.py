"""Piecewise-constant-curvature kinematics of the fiber-reinforced 3-chamber module (seed 004).

Seed 004 (Mak, Naghibi, Lin, Abayazid, "Adaptive control of a soft pneumatic actuator using
experimental characterization data"): one 12 mm soft module with three arc-shaped chambers and an
EM sensor at the tip. Its actuator-space variables are the angles q_i (rad), the tip orientation
"projected on the plane of bending" of chamber i: with only chamber i pressurised the tip bends by
theta = q_i in chamber i's bending plane.

Implemented here, as pure numpy functions:

* eq. (8): q -> (theta, phi) with the chamber separation angle phi_sep
  (``actuator_to_configuration``), and its inverse (theta, phi) -> q with at most two chambers
  active, as the paper actuates (``configuration_to_actuator``),
* eq. (4)-(7): the tip transform T_PCC(theta, phi) with the foot, the constant-curvature body
  and the cap (``tip_transform``, and ``tip_transform_from_actuator`` = eq. 8 then eq. 6-7),
* the inverse of eq. (6)'s rotation, (theta, phi) from a measured tip orientation
  (``configuration_from_tip_rotation``), and points along the module (``centerline``).

Units and frames: angles in radians (the paper reports degrees), lengths in metres. theta is the
bending angle of the tip from the straight orientation, phi the angle of the bending plane about
the module axis z, from x: eq. (5) bends about y by theta, then rotates about z by phi, so the tip
moves towards (cos phi, sin phi). By eq. (8) the bending planes of the single chambers are at
phi = 90 deg (chamber 1), 90 deg + phi_sep (chamber 2) and 90 deg - phi_sep (chamber 3); a
chamber bends the module away from itself, so the chambers sit on the opposite side of the
axis. The paper measured phi_sep = 132 deg (``PHI_SEP``) instead of the geometric 120 deg. It
gives no numeric l_foot, l_body, l_cap, so they are arguments.

Eq. (8):

    theta = sqrt(q1^2 + q2^2 + q3^2 + 2 (q1 q2 + q2 q3 + q1 q3) cos phi_sep),
    phi   = atan2(q1 + (q2 + q3) cos phi_sep, (q3 - q2) sin phi_sep)        (atan2(y, x)).

Ambiguities in the paper and how they are resolved here:

* phi is the direction of the planar sum of q_i times the unit vectors of the three bending
  planes above, but theta is that sum's length only at phi_sep = 120 deg: for another phi_sep,
  pairs (1, 2) and (1, 3) are phi_sep apart while pair (2, 3) is 360 deg - 2 phi_sep apart, yet
  eq. (8) uses cos phi_sep for all three products. The paper validates eq. (8) as printed on the
  two-chamber pair (2, 3) (Section 4.1, Figure 6), so it is implemented as printed: theta and phi
  are both eq. (8), and the inverse solves eq. (8) exactly (direction from phi, magnitude from
  theta). With phi_sep = 120 deg everything reduces to the symmetric vector sum.
* For phi_sep > 120 deg the quadratic form of eq. (8) is indefinite: three chambers pressurised
  together can give theta^2 < 0 (e.g. q1 = q2 = q3). The paper actuates at most two chambers at a
  time (Section 3), which always gives theta^2 >= 0. ``actuator_to_configuration`` raises
  ValueError for theta^2 < 0; ``remove_common_mode`` (subtract min q_i, exact at 120 deg, where a
  common q only lengthens the module) maps any q to the two-chamber form.
* The inverse is not unique for three chambers; ``configuration_to_actuator`` returns the
  two-chamber solution: the chambers whose bending planes bracket phi, q_i >= 0, the third zero.
* Eq. (6) is Rz(phi) Ry(theta) as printed, so the tip frame is turned by phi about its own axis
  compared with a torsion-free bend; ``tip_transform(..., torsion_free=True)`` appends
  Rz(-phi) (same position and tip axis). theta -> 0 is evaluated through
  sin(theta)/theta and (1 - cos theta)/theta, so the straight module is exact.
"""

from __future__ import annotations

import numpy as np

PHI_SEP = np.deg2rad(132.0)
"""Chamber separation angle measured in the paper (rad)."""
PHI_SEP_SYMMETRIC = np.deg2rad(120.0)
"""Geometric separation of three evenly spaced chambers (rad)."""
OUTER_DIAMETER = 0.012
"""Module outer diameter (m)."""
MAX_SINGLE_CHAMBER_ANGLE = np.deg2rad([92.3, 90.4, 79.5])
"""Single-chamber bending angles q_i at 0.4 bar reported in Section 5.2 (rad)."""

_PAIRS = ((0, 2), (0, 1), (1, 2))


def _check_phi_sep(phi_sep):
    phi_sep = float(phi_sep)
    if not (0.5 * np.pi < phi_sep < np.pi):
        raise ValueError("phi_sep must lie in (90 deg, 180 deg)")
    return phi_sep


def _sinc(x):
    return np.sinc(np.asarray(x, dtype=float) / np.pi)


def chamber_directions(phi_sep=PHI_SEP):
    """Bending-plane angles phi (rad, in (-pi, pi]) of chambers 1, 2, 3 acting alone, by eq. (8).

    (90 deg, 90 deg + phi_sep, 90 deg - phi_sep), wrapped.
    """
    phi_sep = _check_phi_sep(phi_sep)
    a = np.array([0.5 * np.pi, 0.5 * np.pi + phi_sep, 0.5 * np.pi - phi_sep])
    return np.arctan2(np.sin(a), np.cos(a))


def _theta_squared(q, phi_sep):
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    return q1 ** 2 + q2 ** 2 + q3 ** 2 + 2.0 * (q1 * q2 + q2 * q3 + q1 * q3) * np.cos(phi_sep)


def actuator_to_configuration(q, phi_sep=PHI_SEP):
    """Bending angle theta and bending-plane angle phi (rad) from actuator angles q (rad), eq. (8).

    q: (..., 3) actuator-space angles of chambers 1-3. Returns (theta, phi), each of shape (...),
    phi in (-pi, pi] (0 where theta = 0). Raises ValueError where theta^2 < 0, which eq. (8)
    allows only for three active chambers with phi_sep > 120 deg (module docstring).
    """
    phi_sep = _check_phi_sep(phi_sep)
    q = np.asarray(q, dtype=float)
    th2 = _theta_squared(q, phi_sep)
    scale = np.max(np.abs(q), axis=-1) ** 2
    if np.any(th2 < -1e-12 * scale):
        raise ValueError("eq. (8) gives theta^2 < 0: more than two chambers active with "
                         "phi_sep > 120 deg; see remove_common_mode")
    theta = np.sqrt(np.maximum(th2, 0.0))
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    phi = np.arctan2(q1 + (q2 + q3) * np.cos(phi_sep), (q3 - q2) * np.sin(phi_sep))
    return theta, phi


def remove_common_mode(q):
    """Subtract min_i q_i from every q_i, leaving at most two active chambers.

    At phi_sep = 120 deg this leaves eq. (8) unchanged (a common q lengthens without bending);
    for other phi_sep it is the reduction to the paper's two-chamber operation.
    """
    q = np.asarray(q, dtype=float)
    return q - np.min(q, axis=-1, keepdims=True)


def configuration_to_actuator(theta, phi, phi_sep=PHI_SEP):
    """Actuator angles q (rad) with at most two chambers active that give (theta, phi) by eq. (8).

    theta >= 0, phi (rad), broadcastable. The two chambers whose bending planes
    (``chamber_directions``) bracket phi get q_i >= 0, the third q = 0. The direction is solved
    from the planar decomposition that eq. (8)'s phi expresses, and the result is scaled so that
    eq. (8)'s theta is met exactly. Returns (..., 3).
    """
    phi_sep = _check_phi_sep(phi_sep)
    theta = np.asarray(theta, dtype=float)
    phi = np.asarray(phi, dtype=float)
    theta, phi = np.broadcast_arrays(theta, phi)
    if np.any(theta < 0.0):
        raise ValueError("theta must be >= 0")
    c = chamber_directions(phi_sep)
    e = np.stack([np.cos(c), np.sin(c)], axis=-1)  # (3, 2)
    u = np.stack([np.cos(phi), np.sin(phi)], axis=-1)  # (..., 2)

    def cross(a, b):
        return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]

    q = np.zeros(theta.shape + (3,))
    done = np.zeros(theta.shape, dtype=bool)
    tol = 1e-12
    for i, j in _PAIRS:
        det = cross(e[i], e[j])
        ai = cross(u, e[j]) / det
        aj = cross(e[i], u) / det
        ok = (ai >= -tol) & (aj >= -tol) & ~done
        a = np.zeros(theta.shape + (3,))
        a[..., i] = np.maximum(ai, 0.0)
        a[..., j] = np.maximum(aj, 0.0)
        norm = np.where(ok, np.sqrt(_theta_squared(a, phi_sep)), 1.0)
        q = np.where(ok[..., None], a * (theta / norm)[..., None], q)
        done |= ok
    return q


def tip_transform(theta, phi, l_body, l_foot=0.0, l_cap=0.0, torsion_free=False):
    """Tip pose T_PCC (4x4) of eq. (4)-(7): foot, constant-curvature body, cap.

    theta, phi (rad), broadcastable; l_body: length of the bending section (m), measured along
    its arc (r = l_body/theta); l_foot, l_cap: rigid lengths below and above it (m). Returns
    (..., 4, 4) in the base frame (z along the straight module):

        R = Rz(phi) Ry(theta)                                                   (eq. 6)
        p = [cos phi (l_cap sin theta - l_body (cos theta - 1)/theta),
             sin phi (l_cap sin theta - l_body (cos theta - 1)/theta),
             l_foot + l_cap cos theta + l_body sin theta/theta]                 (eq. 7)

    torsion_free=True returns Rz(phi) Ry(theta) Rz(-phi) (module docstring).
    """
    theta = np.asarray(theta, dtype=float)
    phi = np.asarray(phi, dtype=float)
    theta, phi = np.broadcast_arrays(theta, phi)
    ct, st, cp, sp = np.cos(theta), np.sin(theta), np.cos(phi), np.sin(phi)
    one_minus_cos_over = theta * 0.5 * _sinc(0.5 * theta) ** 2  # (1 - cos theta)/theta
    radial = l_cap * st + l_body * one_minus_cos_over
    T = np.zeros(theta.shape + (4, 4))
    T[..., 0, 0] = cp * ct
    T[..., 0, 1] = -sp
    T[..., 0, 2] = cp * st
    T[..., 1, 0] = sp * ct
    T[..., 1, 1] = cp
    T[..., 1, 2] = sp * st
    T[..., 2, 0] = -st
    T[..., 2, 1] = 0.0
    T[..., 2, 2] = ct
    T[..., 0, 3] = cp * radial
    T[..., 1, 3] = sp * radial
    T[..., 2, 3] = l_foot + l_cap * ct + l_body * _sinc(theta)
    T[..., 3, 3] = 1.0
    if torsion_free:
        Rz = np.zeros(theta.shape + (3, 3))
        Rz[..., 0, 0] = cp
        Rz[..., 0, 1] = sp
        Rz[..., 1, 0] = -sp
        Rz[..., 1, 1] = cp
        Rz[..., 2, 2] = 1.0
        T[..., :3, :3] = T[..., :3, :3] @ Rz
    return T


def tip_transform_from_actuator(q, l_body, l_foot=0.0, l_cap=0.0, phi_sep=PHI_SEP,
                                torsion_free=False):
    """Tip pose (..., 4, 4) for actuator angles q (..., 3) (rad): eq. (8), then eq. (6)-(7)."""
    theta, phi = actuator_to_configuration(q, phi_sep)
    return tip_transform(theta, phi, l_body, l_foot, l_cap, torsion_free)


def configuration_from_tip_rotation(R):
    """(theta, phi) (rad) from a tip orientation R (..., 3, 3) of the form of eq. (6).

    Uses the tip axis (third column) only, so it also inverts the torsion-free form:
    theta = atan2(hypot(R13, R23), R33) in [0, pi], phi = atan2(R23, R13) (0 when straight).
    """
    R = np.asarray(R, dtype=float)
    theta = np.arctan2(np.hypot(R[..., 0, 2], R[..., 1, 2]), R[..., 2, 2])
    phi = np.arctan2(R[..., 1, 2], R[..., 0, 2])
    return theta, phi


def centerline(theta, phi, l_body, l_foot=0.0, l_cap=0.0, n_points=21):
    """Points (m) along the module axis for one (theta, phi): foot, arc (n_points), cap end.

    Returns (n_points + 2, 3): the base, the n_points arc points from the foot's end to the
    body's end (eq. 4-5 evaluated for the partial arc s * l_body, bending s * theta), the tip.
    """
    s = np.linspace(0.0, 1.0, n_points)
    arc = tip_transform(s * float(theta), np.full_like(s, float(phi)), s * l_body, l_foot, 0.0)
    tip = tip_transform(float(theta), float(phi), l_body, l_foot, l_cap)
    return np.concatenate([np.zeros((1, 3)), arc[:, :3, 3], tip[None, :3, 3]])
