"""Analytic kinematics of the 2-DOF deployable translational parallel manipulator (seed 002).

Seed 002 (Liu et al., "Learning-Based Kinematic Control of a Deployable Manipulator With Long Span
and Low Stiffness"): two identical scissor-like (SLiM) limbs joined by the intermediate link C1C2
and the moving platform B1B2; two rotary servos at the fixed platform drive the link angles
theta1 (at A1) and theta2 (at A2). The moving platform only translates in the XY plane.

Implemented here, as pure numpy functions:

* eq. (1)-(3): forward kinematics of the platform joints B1 and B2 (``forward_kinematics``),
* eq. (4): inverse kinematics (``inverse_kinematics``),
* eq. (5)-(6): the paper's 4x4 Jacobian J_a and its determinant (``paper_jacobian``,
  ``paper_jacobian_determinant``),
* eq. (7): manipulability w = sqrt(det(J J^T)) (``manipulability`` for any J, closed forms in
  ``paper_manipulability`` and ``fk_manipulability``),
* eq. (8): servo command to joint angle, theta = (1750 - pwm) / 10 degrees (``pwm_to_angle``,
  ``angle_to_pwm``),
* the 2x2 Jacobian d(X, Y)/d(theta1, theta2) of eq. (1)-(3) (``jacobian``), derived here because
  the paper's J_a is not that derivative (see below).

Units and frames: lengths in metres, angles in radians (the paper writes millimetres and degrees;
eq. (8) is evaluated in degrees and converted). The base frame {B} has its origin at A1, X along
A1A2 (A2 = (l1, 0)), Y the deployment direction. theta1 is measured at A1 from the -X axis and
theta2 at A2 from the +X axis (this is what the mirrored signs of eq. (1) and (2) encode); both lie
in (0, pi) and the mechanism is folded when both are small. The paper's numbers are the defaults:
l0 = 114 mm (half the SLiM link length 2*l0), l1 = 182 mm (|B1B2| = |C1C2| = |A1A2|), m = 5 zigzag
segments from A2 to C2, n = 14 from A2 to B2.

Closed forms that follow from eq. (1)-(3) (beta = (pi - theta1 - theta2)/2 makes
n*l0*cos(beta)*cos(theta1 + beta) = n*l0*(cos theta1 - cos theta2)/2, and so on):

    X_B1 = n*l0*(cos theta2 - cos theta1)/2,   X_B2 = X_B1 + l1,
    Y_B1 = Y_B2 = n*l0*(sin theta1 + sin theta2)/2,

so the platform stays parallel to A1A2 and the workspace is the disc |B1| <= n*l0 = 1.596 m.

Ambiguities in the paper and how they are resolved here:

* Eq. (4) writes theta1 and theta2 in terms of beta1 without saying how beta1 is obtained from the
  target. By eq. (2), |B1| = n*l0*cos(beta1), so beta1 = arccos(|B1| / (n*l0)). That picks the
  branch beta >= 0, i.e. theta1 + theta2 <= pi. The forward map is two-to-one on (0, pi)^2:
  (theta1, theta2) and (pi - theta2, pi - theta1) reach the same point. The servo range
  [5 deg, 65 deg] lies entirely on the beta > 0 branch, so the inverse is unique there.
* The paper does not say which point of the moving platform its reported (X, Y) are. The gripper
  sits "on the middle of the moving platform", and the trajectories of Section IV-A lie inside the
  [5 deg, 65 deg] workspace when read as the platform midpoint (not all of them do when read as
  B1), so ``point="center"`` is offered next to the paper's B1 and B2.
* The paper's J_a (eq. 5) is dimensionless and 4x4; the paper does not state which rates it
  relates, and it is not the derivative of eq. (1)-(2): that derivative is
  (n*l0/2)*[[sin theta1, -sin theta2], [cos theta1, cos theta2]], with determinant
  (n*l0/2)^2 * sin(theta1 + theta2), singular where the scissors are fully stretched
  (theta1 + theta2 = pi), while eq. (6) is singular at theta_i in {0, pi}. Both are implemented,
  under distinct names. For a square matrix eq. (7) reduces to |det J|, so the paper's
  manipulability is 2*n*|sin theta1 * sin theta2|. Both measures fall toward the folded
  configuration (small theta1, theta2), which is what the paper describes; they differ near the
  fully deployed configuration theta1 = theta2 = 90 deg, outside the servo range.
"""

from __future__ import annotations

import numpy as np

L0 = 0.114
"""Half SLiM link length l0 (m); the scissor links are 2*l0 long (paper: 114 mm)."""
L1 = 0.182
"""Length of B1B2, C1C2 and A1A2 (m) (paper: 182 mm)."""
M_SEGMENTS = 5
"""m: zigzag segments between A2 and C2."""
N_SEGMENTS = 14
"""n: zigzag segments between A2 and B2."""

PWM_MIN = 1100
PWM_MAX = 1700
"""Servo command range of the dataset (Section III-C)."""
ANGLE_MIN = np.deg2rad(5.0)
ANGLE_MAX = np.deg2rad(65.0)
"""Joint-angle range (rad) that eq. (8) gives for pwm in [PWM_MIN, PWM_MAX]: [5 deg, 65 deg]."""
PAPER_ANGLE_MIN = np.deg2rad(5.0)
PAPER_ANGLE_MAX = np.deg2rad(175.0)
"""Joint-angle range (rad) of the manipulability study of Section II-B (Fig. 2)."""

_POINT_OFFSET = {"B1": 0.0, "B2": 1.0, "center": 0.5}


def _offset(point: str, l1: float) -> float:
    try:
        return _POINT_OFFSET[point] * l1
    except KeyError:
        raise ValueError(f"point must be one of {sorted(_POINT_OFFSET)}, got {point!r}") from None


def pwm_to_angle(pwm):
    """Joint angle (rad) of a servo command, eq. (8): theta = (1750 - pwm)/10 in degrees.

    pwm: servo pulse width command (the paper's integer units, microseconds), scalar or array.
    pwm = 1100 gives 65 deg (deployed end of the range), pwm = 1700 gives 5 deg (folded end).
    No range check: see ``PWM_MIN``/``PWM_MAX``.
    """
    return np.deg2rad((1750.0 - np.asarray(pwm, dtype=float)) / 10.0)


def angle_to_pwm(theta):
    """Servo command for a joint angle theta (rad), the inverse of eq. (8): pwm = 1750 - 10*deg.

    Returns float commands (round them for the hardware); no range check.
    """
    return 1750.0 - 10.0 * np.rad2deg(np.asarray(theta, dtype=float))


def beta(theta1, theta2):
    """Scissor half-angle beta1 = beta2 (rad) of eq. (3): (pi - theta1 - theta2)/2."""
    return 0.5 * (np.pi - np.asarray(theta1, dtype=float) - np.asarray(theta2, dtype=float))


def platform_joints(theta1, theta2, l0: float = L0, l1: float = L1, n: int = N_SEGMENTS):
    """Positions (m) of the platform joints B1 and B2, eq. (1) and (2) with beta from eq. (3).

    theta1, theta2: joint angles (rad), broadcastable. Returns (B1, B2), each of shape (..., 2)
    holding (X, Y) in the base frame {B} (origin A1).
    """
    t1 = np.asarray(theta1, dtype=float)
    t2 = np.asarray(theta2, dtype=float)
    b = beta(t1, t2)
    reach = n * l0 * np.cos(b)
    b1 = np.stack([-reach * np.cos(t1 + b), reach * np.sin(t1 + b)], axis=-1)  # eq. (2)
    b2 = np.stack([reach * np.cos(t2 + b) + l1, reach * np.sin(t2 + b)], axis=-1)  # eq. (1)
    return b1, b2


def forward_kinematics(theta1, theta2, point: str = "B1", l0: float = L0, l1: float = L1,
                       n: int = N_SEGMENTS):
    """Platform position (m) for joint angles (rad), eq. (1)-(3).

    point: "B1" (eq. 2, the point eq. 4 inverts), "B2" (eq. 1) or "center" (midpoint of B1B2,
    where the gripper is mounted). Returns an array of shape (..., 2) = (X, Y) in {B}.
    """
    b1, _ = platform_joints(theta1, theta2, l0=l0, l1=l1, n=n)
    return b1 + np.array([_offset(point, l1), 0.0])


def inverse_kinematics(x, y, point: str = "B1", l0: float = L0, l1: float = L1,
                       n: int = N_SEGMENTS):
    """Joint angles (rad) that put ``point`` at (x, y) (m), eq. (4).

    The target is first moved to B1 (x - offset of ``point``); then beta1 = arccos(|B1|/(n*l0))
    (from eq. 2, the step eq. 4 leaves implicit) and

        theta1 = arccos(X_B1 / (-n*l0*cos beta1)) - beta1,
        theta2 = pi - arccos(X_B1 / (-n*l0*cos beta1)) - beta1,             (eq. 4)

    which is the branch theta1 + theta2 <= pi. Returns (theta1, theta2) with the broadcast shape
    of x, y. Raises ValueError for targets outside the workspace disc 0 < |B1| <= n*l0 or below
    the base line (Y < 0), where eq. (4) has no solution with angles in (0, pi).
    """
    xb = np.asarray(x, dtype=float) - _offset(point, l1)
    yb = np.asarray(y, dtype=float)
    xb, yb = np.broadcast_arrays(xb, yb)
    span = n * l0
    r = np.hypot(xb, yb)
    tol = 1e-12 * span
    if np.any(yb < -tol) or np.any(r <= 0.0) or np.any(r > span + tol):
        raise ValueError(
            f"target outside the workspace: need Y >= 0 and 0 < |B1| <= n*l0 = {span:.6g} m")
    b = np.arccos(np.clip(r / span, -1.0, 1.0))
    # X_B1 / (-n l0 cos beta1) = -X_B1 / |B1|
    a = np.arccos(np.clip(-xb / r, -1.0, 1.0))
    return a - b, np.pi - a - b


def jacobian(theta1, theta2, l0: float = L0, n: int = N_SEGMENTS):
    """Jacobian d(X, Y)/d(theta1, theta2) (m/rad) of eq. (1)-(3), shape (..., 2, 2).

    Derived from the closed forms in the module docstring:
    J = (n*l0/2) * [[sin theta1, -sin theta2], [cos theta1, cos theta2]]. It is the same for B1,
    B2 and the midpoint, since the platform translates. det J = (n*l0/2)^2 sin(theta1 + theta2).
    """
    t1, t2 = np.broadcast_arrays(np.asarray(theta1, dtype=float), np.asarray(theta2, dtype=float))
    k = 0.5 * n * l0
    return k * np.stack([np.stack([np.sin(t1), -np.sin(t2)], axis=-1),
                         np.stack([np.cos(t1), np.cos(t2)], axis=-1)], axis=-2)


def paper_jacobian(theta1, theta2, m: int = M_SEGMENTS, n: int = N_SEGMENTS):
    """The paper's Jacobian J_a = [J_a1 J_a2 J_a3 J_a4] of eq. (5), dimensionless, shape (..., 4, 4).

    Transcribed as printed; the paper does not state which rates J_a relates and it is not the
    derivative of eq. (1)-(2) (that is ``jacobian``). Its determinant is eq. (6).
    """
    t1, t2 = np.broadcast_arrays(np.asarray(theta1, dtype=float), np.asarray(theta2, dtype=float))
    s1, s2 = np.sin(t1), np.sin(t2)
    zero, one = np.zeros_like(s1), np.ones_like(s1)
    c3x = -n * (s1 + s2) / 2.0
    c3y = (1 - m) * (s1 - s2) / 2.0
    cols = [
        [-n * s1, (1 - m) * s1, zero, zero],  # J_a1
        [-n * s2, -(1 + m) * s2, zero, zero],  # J_a2
        [c3x, c3y, one, zero],  # J_a3
        [c3x, c3y, zero, one],  # J_a4
    ]
    return np.stack([np.stack(c, axis=-1) for c in cols], axis=-1)


def paper_jacobian_determinant(theta1, theta2, n: int = N_SEGMENTS):
    """|J_a| = 2 n sin(theta1) sin(theta2), eq. (6); zero for theta_i in {0, pi}."""
    return 2.0 * n * np.sin(np.asarray(theta1, dtype=float)) * np.sin(np.asarray(theta2, dtype=float))


def manipulability(J):
    """Manipulability w = sqrt(det(J J^T)), eq. (7), for Jacobians of shape (..., r, c), r <= c.

    Units: product of the units of J's singular values (m^2/rad^2 for ``jacobian``, none for
    ``paper_jacobian``).
    """
    J = np.asarray(J, dtype=float)
    return np.sqrt(np.maximum(np.linalg.det(J @ np.swapaxes(J, -1, -2)), 0.0))


def paper_manipulability(theta1, theta2, n: int = N_SEGMENTS):
    """Eq. (7) applied to the paper's square J_a: w = |eq. (6)| = 2 n |sin theta1 sin theta2|."""
    return np.abs(paper_jacobian_determinant(theta1, theta2, n=n))


def fk_manipulability(theta1, theta2, l0: float = L0, n: int = N_SEGMENTS):
    """Eq. (7) applied to ``jacobian``: w = (n*l0/2)^2 |sin(theta1 + theta2)| (m^2/rad^2)."""
    s = np.asarray(theta1, dtype=float) + np.asarray(theta2, dtype=float)
    return (0.5 * n * l0) ** 2 * np.abs(np.sin(s))
