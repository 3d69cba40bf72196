"""Configuration parametrisation, eq. (1)-(2) and Algorithm 1 of the trunk-like arm, seed 003.

The paper gives no numeric segment size; L0 and d below are test values of a plausible magnitude.
"""

import numpy as np
import pytest

from softenvs.robots.trunk_arm import configuration as C

L0 = np.array([0.11, 0.10, 0.09])  # m, rest lengths of S1..S3 (test values)
D = np.array([0.014, 0.0125, 0.011])  # m, cross-section radii (test values)


def _random_q(rng, n, d, max_angle=2.8):
    """q with bending angles up to max_angle rad (< pi) and delta_L in [-5, 20] mm."""
    ang = rng.uniform(0.0, max_angle, n)
    az = rng.uniform(-np.pi, np.pi, n)
    return np.stack([d * ang * np.cos(az), d * ang * np.sin(az), rng.uniform(-0.005, 0.02, n)], -1)


def _rodrigues(axis, angle):
    k = np.asarray(axis, dtype=float)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def test_eq1_is_a_rotation_about_the_bending_axis():
    rng = np.random.default_rng(0)
    for q in _random_q(rng, 50, D[0]):
        for s in (0.3, 1.0):
            T = C.segment_transform(q, L0[0], D[0], s)
            R = T[:3, :3]
            np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
            assert np.isclose(np.linalg.det(R), 1.0)
            delta = np.hypot(q[0], q[1])
            axis = np.array([q[1], -q[0], 0.0]) / delta
            np.testing.assert_allclose(R, _rodrigues(axis, s * delta / D[0]), atol=1e-12)
            np.testing.assert_array_equal(T[3], [0, 0, 0, 1])


def test_eq1_translation_matches_printed_formula_at_s1():
    rng = np.random.default_rng(1)
    for q in _random_q(rng, 20, D[1]):
        dx, dy, dl = q
        delta = np.hypot(dx, dy)
        S, Cc = np.sin(delta / D[1]), np.cos(delta / D[1]) - 1
        t = D[1] * (L0[1] + dl) / delta ** 2 * np.array([Cc * dx, Cc * dy, S * delta])
        np.testing.assert_allclose(C.segment_transform(q, L0[1], D[1])[:3, 3], t, atol=1e-14)


def test_eq1_backbone_is_an_arc_tangent_to_the_frame():
    """dt/ds = (L0 + delta_L) R(s) e_z: holds without the printed s_i factor, fails with it."""
    q = np.array([0.012, -0.007, 0.008])
    s = np.linspace(0.05, 0.95, 19)
    h = 1e-6
    dt = (C.segment_transform(q, L0[0], D[0], s + h)[:, :3, 3]
          - C.segment_transform(q, L0[0], D[0], s - h)[:, :3, 3]) / (2 * h)
    Rz = C.segment_transform(q, L0[0], D[0], s)[:, :3, 2]
    np.testing.assert_allclose(dt, (L0[0] + q[2]) * Rz, atol=1e-8)
    pts = C.backbone(q[None], L0[0], D[0], n_points=4001)[0, :, :3, 3]
    arc = np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1))
    assert np.isclose(arc, L0[0] + q[2], rtol=1e-7)
    # straight segment: the point s sits at s * L along z
    T = C.segment_transform([0.0, 0.0, 0.01], L0[0], D[0], s)
    np.testing.assert_allclose(T[:, :3, 3], np.outer(s * (L0[0] + 0.01), [0, 0, 1]), atol=1e-15)


def test_eq1_is_smooth_through_the_straight_configuration():
    q0 = np.array([0.0, 0.0, 0.004])
    T0 = C.segment_transform(q0, L0[0], D[0])
    assert np.all(np.isfinite(T0))
    np.testing.assert_allclose(T0[:3, :3], np.eye(3), atol=0)
    for eps in (1e-14, 1e-10, 1e-7):
        T = C.segment_transform(q0 + [eps, -eps, 0.0], L0[0], D[0])
        # first order: tip displacement -L eps/(2 d) per unit of Delta
        np.testing.assert_allclose(T[:2, 3], -(L0[0] + 0.004) * np.array([eps, -eps]) / (2 * D[0]),
                                   rtol=1e-6, atol=1e-20)


def test_eq2_chain_is_the_product_of_segment_transforms():
    rng = np.random.default_rng(2)
    qs = np.stack([_random_q(rng, 1, D[i])[0] for i in range(3)])
    Ts = C.forward_kinematics(qs, L0, D)
    T1, T2, T3 = (C.segment_transform(qs[i], L0[i], D[i]) for i in range(3))
    np.testing.assert_allclose(Ts[0], T1, atol=1e-15)
    np.testing.assert_allclose(Ts[1], T1 @ T2, atol=1e-15)
    np.testing.assert_allclose(Ts[2], T1 @ T2 @ T3, atol=1e-15)
    bb = C.backbone(qs, L0, D, n_points=11)
    np.testing.assert_allclose(bb[:, -1], Ts, atol=1e-15)
    np.testing.assert_allclose(bb[1, 0], Ts[0], atol=1e-15)  # segments join continuously


def test_algorithm1_round_trip_three_segments_random():
    rng = np.random.default_rng(3)
    for _ in range(200):
        qs = np.stack([_random_q(rng, 1, D[i])[0] for i in range(3)])
        q_hat = C.configuration_from_poses(C.forward_kinematics(qs, L0, D), L0, D)
        np.testing.assert_allclose(q_hat, qs, rtol=0, atol=1e-12)


def test_algorithm1_round_trip_batched():
    rng = np.random.default_rng(4)
    qs = np.stack([np.stack([_random_q(rng, 1, D[i])[0] for i in range(3)]) for _ in range(64)])
    poses = np.stack([C.forward_kinematics(q, L0, D) for q in qs])
    np.testing.assert_allclose(C.configuration_from_poses(poses, L0, D), qs, atol=1e-12)


@pytest.mark.parametrize("scale", [0.0, 1e-15, 1e-12, 1e-9, 1e-6, 1e-3])
def test_algorithm1_near_straight_has_no_blow_up(scale):
    rng = np.random.default_rng(5)
    qs = np.stack([_random_q(rng, 1, D[i], max_angle=1.0)[0] for i in range(3)])
    qs[:, :2] *= scale  # bending angles down to zero in every segment
    qs[1] = [0.0, 0.0, 0.0]  # one segment exactly at rest
    q_hat = C.configuration_from_poses(C.forward_kinematics(qs, L0, D), L0, D)
    assert np.all(np.isfinite(q_hat))
    np.testing.assert_allclose(q_hat, qs, rtol=0, atol=1e-13)
    if scale > 0:
        # bending direction survives even for tiny Delta
        np.testing.assert_allclose(np.arctan2(q_hat[[0, 2], 1], q_hat[[0, 2], 0]),
                                   np.arctan2(qs[[0, 2], 1], qs[[0, 2], 0]), atol=1e-6)


def test_verbatim_algorithm1_agrees_when_bent_and_fails_when_straight():
    rng = np.random.default_rng(6)
    qs = np.stack([_random_q(rng, 1, D[i], max_angle=2.5)[0] for i in range(3)])
    qs[:, :2] = np.where(np.abs(qs[:, :2]) < 1e-3, 1e-3, qs[:, :2])
    poses = C.forward_kinematics(qs, L0, D)
    np.testing.assert_allclose(C.algorithm1_verbatim(poses, L0, D), qs, atol=1e-9)
    straight = C.forward_kinematics(np.array([[0.0, 0.0, 0.01]] * 3), L0, D)
    assert np.all(np.isnan(C.algorithm1_verbatim(straight, L0, D)[:, :2]))
    np.testing.assert_allclose(C.configuration_from_poses(straight, L0, D),
                               [[0.0, 0.0, 0.01]] * 3, atol=1e-15)
    # bends below ~1e-8 rad: cos rounds to 1 and the transcription is 0/0 again
    nearly = np.array([[1e-11, 2e-11, 0.0]] * 3)
    poses = C.forward_kinematics(nearly, L0, D)
    assert np.all(poses[:, 2, 2] == 1.0)
    assert np.all(np.isnan(C.algorithm1_verbatim(poses, L0, D)[:, :2]))
    q_hat = C.configuration_from_poses(poses, L0, D)
    np.testing.assert_allclose(q_hat[:, :2], nearly[:, :2], rtol=1e-9, atol=0)
    np.testing.assert_allclose(q_hat[:, 2], 0.0, atol=1e-15)


def _line_length(q, L0_, d, alpha, n=4001):
    """Length of the material line at angle alpha on radius d, by chords along s."""
    s = np.linspace(0.0, 1.0, n)
    T = C.segment_transform(q, L0_, d, s)
    p = d * np.array([np.cos(alpha), np.sin(alpha), 0.0])
    pts = T[:, :3, 3] + T[:, :3, :3] @ p
    return np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1))


def test_lengths_along_the_actuators_follow_eq1_geometry():
    rng = np.random.default_rng(7)
    for q in _random_q(rng, 5, D[2], max_angle=2.0):
        lengths = C.lengths_from_configuration(q, L0[2])
        measured = [_line_length(q, L0[2], D[2], a) for a in C.ACTUATOR_ANGLES]
        np.testing.assert_allclose(lengths, measured, rtol=0, atol=2e-8)
        # the combinations of Section II-B, with actuators 1..4 at +x, +y, -x, -y
        L1, L2, L3, L4 = lengths
        np.testing.assert_allclose([(L1 - L3) / 2, (L2 - L4) / 2, np.mean(lengths) - L0[2]], q,
                                   atol=1e-15)
        np.testing.assert_allclose(C.configuration_from_lengths(lengths, L0[2]), q, atol=1e-15)


def test_configuration_from_lengths_general_angles():
    rng = np.random.default_rng(8)
    angles = np.deg2rad([10.0, 100.0, 170.0, 265.0, 300.0])
    q = _random_q(rng, 30, D[0])
    L = C.lengths_from_configuration(q, L0[0], angles)
    np.testing.assert_allclose(C.configuration_from_lengths(L, L0[0], angles), q, atol=1e-14)


def test_inflation_directions_of_section_iva():
    """Inflating actuator 1, 2, 3, 4 (lengthening it) bends the segment along -x, -y, +x, +y,
    with delta_L > 0; inflating all four extends it straight."""
    eps = 0.004
    expected = [(-1, 0), (0, -1), (1, 0), (0, 1)]
    for k, (sx, sy) in enumerate(expected):
        lengths = np.full(4, L0[2])
        lengths[k] += eps
        q = C.configuration_from_lengths(lengths, L0[2])
        tip = C.segment_transform(q, L0[2], D[2])[:3, 3]
        assert q[2] > 0
        assert np.sign(np.round(tip[0], 12)) == sx and np.sign(np.round(tip[1], 12)) == sy
    q = C.configuration_from_lengths(np.full(4, L0[2] + eps), L0[2])
    np.testing.assert_allclose(q, [0.0, 0.0, eps], atol=1e-16)
    np.testing.assert_allclose(C.segment_transform(q, L0[2], D[2])[:3, 3], [0, 0, L0[2] + eps],
                               atol=1e-16)
    assert np.isclose(C.bending_angle([0.02, 0.0, 0.0], 0.01), 2.0)
