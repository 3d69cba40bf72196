"""Configuration parametrisation and Algorithm 1 of the trunk-like arm (seed 003).

Seed 003 (Truby, Della Santina, Rus, "Distributed Proprioception of 3D Configuration in Soft,
Sensorized Robots via Deep Learning"): three soft segments in series, each with four fluidic
actuators in a cross and a sensor over each actuator. Each segment's configuration is
q_i = (Delta_x, Delta_y, delta_L) (m), valid under constant curvature and homogeneous elongation.

Implemented here, as pure numpy functions:

* eq. (1): the segment transform T^i_{i-1}(s; q_i) (``segment_transform``),
* eq. (2): the chain T^i_0(s, q) = T^1_0(1, q_1) ... T^i_{i-1}(s, q_i) (``forward_kinematics``,
  ``backbone``),
* Algorithm 1: configuration q from motion-capture poses of each segment's end
  (``configuration_from_poses``; ``algorithm1_verbatim`` is the line-by-line transcription),
* the length combinations Delta_x, Delta_y, delta_L of Section II-B and their inverse under
  constant curvature (``configuration_from_lengths``, ``lengths_from_configuration``).

Units: lengths in metres, angles in radians. L0 is a segment's rest length, d the radius of its
cross-section; the tip of a segment is bent by the angle |Delta|/d with Delta = (Delta_x, Delta_y),
towards -(Delta_x, Delta_y)/|Delta| in {S_{i-1}}; its backbone has length L0 + delta_L. The paper
gives no numeric L0 or d, so both are arguments.

Eq. (1) reads, with Delta = |(Delta_x, Delta_y)|, S = sin(s Delta/d), C = cos(s Delta/d) - 1:

    R = [[1 + Dx^2 C/Delta^2,  Dx Dy C/Delta^2,    -Dx S/Delta],
         [Dx Dy C/Delta^2,     1 + Dy^2 C/Delta^2, -Dy S/Delta],
         [Dx S/Delta,          Dy S/Delta,         1 + C      ]],
    t = d (L0 + delta_L)/Delta^2 * [C Dx, C Dy, S Delta].

R is the rotation by s*Delta/d about the axis (Dy, -Dx, 0)/Delta. Every ratio above has a finite
limit at Delta -> 0 (S/Delta -> s/d, C/Delta^2 -> -s^2/(2 d^2)); they are evaluated through
sinc(x) = sin(x)/x and (1 - cos x)/x^2 = sinc(x/2)^2 / 2, so straight and near-straight segments
are exact, with no 0/0.

Ambiguities in the paper and how they are resolved here:

* The printed t^i_{i-1}(s_i) carries a factor s_i in front: d_i s_i (L0,i + delta_Li)/Delta^2.
  With it, t(s) is not tangent to R(s) e_z and a straight segment would put s = 1/2 at a quarter
  of its length; without it, dt/ds = (L0 + delta_L) R(s) e_z and the arc has length L0 + delta_L.
  The factor is dropped. Both forms agree at s = 1, the only value Algorithm 1 uses.
* Algorithm 1 divides by sin(Delta/d) and by R[3,3] - 1, which vanish for a straight segment
  (0/0, NaN, and also for any bend below about 1e-8 rad, where R[3,3] rounds to 1).
  ``configuration_from_poses`` runs the same steps with the quotients written through sinc,
  Delta/sin(Delta/d) = d/sinc(theta) and Delta^2/(R33 - 1) = -2 d^2/sinc(theta/2)^2, which have
  finite limits, so the result is exact through the straight configuration. It also takes
  theta = arccos(R33) as atan2(sin, R33), with sin from the rotation's third row and column
  (identical for an exact rotation of eq. 1, and accurate near straight where arccos is not; the
  returned q is insensitive to that error). Bending angles must be below pi (arccos' range;
  sin(Delta/d) = 0 again at pi).
* The printed combinations Delta_x = (L2 - L1)/2, Delta_y = (L4 - L3)/2 pair neighbouring
  actuators, while Section IV-A says that inflating actuators 1, 2, 3, 4 bends the segment along
  -x, -y, +x, +y, i.e. actuators 1, 2, 3, 4 sit at +x, +y, -x, -y (x pointing at the first sensor,
  as Section II-B says). Under eq. (1) a line parallel to the axis at angle alpha on radius d has
  length L0 + delta_L + cos(alpha) Delta_x + sin(alpha) Delta_y (exact for constant curvature), so
  with that placement Delta_x = (L1 - L3)/2 and Delta_y = (L2 - L4)/2, and delta_L is, as printed,
  the mean of the four lengths minus L0. The length functions take the angles as an argument and
  default to ``ACTUATOR_ANGLES`` = (0, pi/2, pi, 3 pi/2).
"""

from __future__ import annotations

import numpy as np

N_SEGMENTS = 3
N_ACTUATORS = 4
ACTUATOR_ANGLES = np.array([0.0, 0.5 * np.pi, np.pi, 1.5 * np.pi])
"""Angles (rad) about the segment axis, from local x, of the lines along actuators/sensors 1-4."""


def _sinc(x):
    """sin(x)/x with the value 1 at 0."""
    return np.sinc(np.asarray(x, dtype=float) / np.pi)


def _versc(x):
    """(1 - cos x)/x^2 with the value 1/2 at 0."""
    return 0.5 * _sinc(0.5 * np.asarray(x, dtype=float)) ** 2


def bending_angle(q, d):
    """Tip bending angle |Delta|/d (rad) of segments with configuration q (..., 3) and radius d (m)."""
    q = np.asarray(q, dtype=float)
    return np.hypot(q[..., 0], q[..., 1]) / d


def segment_transform(q, L0, d, s=1.0):
    """T^i_{i-1}(s; q_i) of eq. (1): pose of the point s in [0, 1] of a segment in {S_{i-1}}.

    q: (..., 3) = (Delta_x, Delta_y, delta_L) in m; L0: rest length (m); d: cross-section radius
    (m); s: curve coordinate, broadcastable against q[..., 0]. Returns (..., 4, 4) homogeneous
    transforms. The printed factor s_i in front of t is not applied (module docstring).
    """
    q = np.asarray(q, dtype=float)
    dx, dy, dl = q[..., 0], q[..., 1], q[..., 2]
    s = np.asarray(s, dtype=float)
    dx, dy, dl, s = np.broadcast_arrays(dx, dy, dl, s)
    length = L0 + dl
    theta = s * np.hypot(dx, dy) / d
    s_over = (s / d) * _sinc(theta)  # S / Delta
    c_over = -((s / d) ** 2) * _versc(theta)  # C / Delta^2
    c = -2.0 * np.sin(0.5 * theta) ** 2  # C = cos(theta) - 1
    T = np.zeros(dx.shape + (4, 4))
    T[..., 0, 0] = 1.0 + dx * dx * c_over
    T[..., 0, 1] = dx * dy * c_over
    T[..., 0, 2] = -dx * s_over
    T[..., 1, 0] = dx * dy * c_over
    T[..., 1, 1] = 1.0 + dy * dy * c_over
    T[..., 1, 2] = -dy * s_over
    T[..., 2, 0] = dx * s_over
    T[..., 2, 1] = dy * s_over
    T[..., 2, 2] = 1.0 + c
    T[..., 0, 3] = d * length * dx * c_over
    T[..., 1, 3] = d * length * dy * c_over
    T[..., 2, 3] = d * length * s_over
    T[..., 3, 3] = 1.0
    return T


def _per_segment(value, n: int, name: str):
    v = np.broadcast_to(np.asarray(value, dtype=float), (n,))
    if np.any(v <= 0.0):
        raise ValueError(f"{name} must be positive")
    return v


def forward_kinematics(qs, L0, d):
    """Poses T^i_0(1, q) (i = 1..n) of every segment's end in the base frame {S_0}, eq. (2).

    qs: (n, 3) configurations (m); L0, d: rest lengths and radii (m), scalars or (n,). Returns
    (n, 4, 4).
    """
    qs = np.atleast_2d(np.asarray(qs, dtype=float))
    n = qs.shape[0]
    L0s, ds = _per_segment(L0, n, "L0"), _per_segment(d, n, "d")
    out = np.empty((n, 4, 4))
    T = np.eye(4)
    for i in range(n):
        T = T @ segment_transform(qs[i], L0s[i], ds[i], 1.0)
        out[i] = T
    return out


def backbone(qs, L0, d, n_points: int = 21):
    """The shape S of the whole robot: poses T^i_0(s, q) at n_points values of s per segment.

    Eq. (2) with s in linspace(0, 1, n_points). Returns (n_segments, n_points, 4, 4); positions are
    ``[..., :3, 3]``.
    """
    qs = np.atleast_2d(np.asarray(qs, dtype=float))
    n = qs.shape[0]
    L0s, ds = _per_segment(L0, n, "L0"), _per_segment(d, n, "d")
    s = np.linspace(0.0, 1.0, n_points)
    out = np.empty((n, n_points, 4, 4))
    base = np.eye(4)
    for i in range(n):
        out[i] = base @ segment_transform(qs[i], L0s[i], ds[i], s)
        base = out[i, -1]
    return out


def _relative(T_prev, T_i):
    """(T_prev)^-1 T_i for rigid transforms."""
    R, t = T_prev[..., :3, :3], T_prev[..., :3, 3]
    Rt = np.swapaxes(R, -1, -2)
    rel = np.empty(np.broadcast_shapes(T_prev.shape, T_i.shape))
    rel[..., :3, :3] = Rt @ T_i[..., :3, :3]
    rel[..., :3, 3] = (Rt @ (T_i[..., :3, 3] - t)[..., None])[..., 0]
    rel[..., 3, :] = (0.0, 0.0, 0.0, 1.0)
    return rel


def _check_poses(poses):
    poses = np.asarray(poses, dtype=float)
    if poses.ndim < 3 or poses.shape[-2:] != (4, 4):
        raise ValueError("poses must have shape (..., n_segments, 4, 4)")
    return poses


def _chain_relative(poses):
    prev = np.concatenate([np.broadcast_to(np.eye(4), poses[..., :1, :, :].shape),
                           poses[..., :-1, :, :]], axis=-3)
    return _relative(prev, poses)


def configuration_from_poses(poses, L0, d):
    """Algorithm 1: configurations q_i from the poses T^i_0(1) of each segment's end, robustly.

    poses: (..., n, 4, 4) motion-capture poses in {S_0}, segment order; L0, d: rest lengths and
    radii (m), scalars or (n,). Returns (..., n, 3) = (Delta_x, Delta_y, delta_L) in m. Steps:

        T^i_{i-1}(1) = (T^{i-1}_0(1))^-1 T^i_0(1),          T^0_0 = I
        Delta_i  = arccos(R[3,3]) d_i
        delta_Li = t[3] Delta_i / (d_i sin(Delta_i/d_i)) - L0,i
        Delta_x,i = t[1] Delta_i^2 / (d_i (L0,i + delta_Li)(R[3,3] - 1))
        Delta_y,i = t[2] Delta_i^2 / (d_i (L0,i + delta_Li)(R[3,3] - 1))

    evaluated without the removable singularity of the straight segment: with
    theta = Delta/d = atan2(sin, R33) (= arccos R33), Delta/sin(Delta/d) = d/sinc(theta) and
    Delta^2/(R33 - 1) = -2 d^2/sinc(theta/2)^2. Valid for bending angles below pi. For measured
    poses that are not exactly of the form of eq. (1), theta combines R33 with the tilt of the
    tip axis instead of R33 alone; the two agree to the measurement noise.
    """
    poses = _check_poses(poses)
    n = poses.shape[-3]
    L0s, ds = _per_segment(L0, n, "L0"), _per_segment(d, n, "d")
    rel = _chain_relative(poses)
    R, t = rel[..., :3, :3], rel[..., :3, 3]
    sin_theta = 0.5 * (np.hypot(R[..., 0, 2], R[..., 1, 2]) + np.hypot(R[..., 2, 0], R[..., 2, 1]))
    theta = np.arctan2(sin_theta, R[..., 2, 2])
    length = t[..., 2] / _sinc(theta)
    scale = -2.0 * ds / (length * _sinc(0.5 * theta) ** 2)
    return np.stack([t[..., 0] * scale, t[..., 1] * scale, length - L0s], axis=-1)


def algorithm1_verbatim(poses, L0, d):
    """Algorithm 1 exactly as printed (same inputs and output as ``configuration_from_poses``).

    Kept as the reference transcription: it returns NaN (0/0) for a straight segment and for any
    bend small enough that R[3,3] rounds to 1 (below about 1e-8 rad in double precision), and
    its intermediate Delta_i carries a relative error of order eps/theta^2 near straight (the
    error cancels in Delta_x, Delta_y). Use ``configuration_from_poses``.
    """
    poses = _check_poses(poses)
    n = poses.shape[-3]
    L0s, ds = _per_segment(L0, n, "L0"), _per_segment(d, n, "d")
    rel = _chain_relative(poses)
    R, t = rel[..., :3, :3], rel[..., :3, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        r33 = R[..., 2, 2]
        delta = np.arccos(np.clip(r33, -1.0, 1.0)) * ds
        dl = t[..., 2] * delta / (ds * np.sin(delta / ds)) - L0s
        den = ds * (L0s + dl) * (r33 - 1.0)
        dx = t[..., 0] * delta ** 2 / den
        dy = t[..., 1] * delta ** 2 / den
    return np.stack([dx, dy, dl], axis=-1)


def lengths_from_configuration(q, L0, angles=ACTUATOR_ANGLES):
    """Lengths (m) of the lines parallel to the axis at the given angles, for configuration q.

    Under eq. (1) a line at angle alpha (from local x) on the cross-section's radius d has length
    L0 + delta_L + cos(alpha) Delta_x + sin(alpha) Delta_y, independent of d (exact for
    constant curvature). q: (..., 3); returns (..., len(angles)).
    """
    q = np.asarray(q, dtype=float)
    a = np.asarray(angles, dtype=float)
    return (L0 + q[..., 2:3]) + np.cos(a) * q[..., 0:1] + np.sin(a) * q[..., 1:2]


def configuration_from_lengths(lengths, L0, angles=ACTUATOR_ANGLES):
    """Configuration q = (Delta_x, Delta_y, delta_L) (m) from lengths along the actuators (m).

    The combinations of Section II-B: with the default cross (actuators 1-4 at +x, +y, -x, -y),
    Delta_x = (L1 - L3)/2, Delta_y = (L2 - L4)/2 and delta_L = mean(L) - L0. For other angles the
    least-squares solution of ``lengths_from_configuration`` (which it inverts exactly for
    lengths of a constant-curvature segment). lengths: (..., len(angles)).
    """
    lengths = np.asarray(lengths, dtype=float)
    a = np.asarray(angles, dtype=float)
    A = np.stack([np.cos(a), np.sin(a), np.ones_like(a)], axis=-1)
    pinv = np.linalg.pinv(A)  # (3, n)
    sol = lengths @ pinv.T
    return np.stack([sol[..., 0], sol[..., 1], sol[..., 2] - L0], axis=-1)
