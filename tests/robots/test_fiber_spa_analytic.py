"""PCC kinematics and eq. (8) of the fiber-reinforced 3-chamber module, seed 004.

The paper gives no numeric foot, body and cap lengths; the values below are test values.
"""

import numpy as np
import pytest

from softenvs.robots.fiber_spa import kinematics as K

L_FOOT, L_BODY, L_CAP = 0.004, 0.030, 0.006  # m (test values)


def _wrap(a):
    return np.arctan2(np.sin(a), np.cos(a))


def _Rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def _Ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def _H(R=np.eye(3), p=(0, 0, 0)):
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def test_chamber_directions():
    np.testing.assert_allclose(K.chamber_directions(K.PHI_SEP), np.deg2rad([90.0, -138.0, -42.0]),
                               atol=1e-12)
    np.testing.assert_allclose(K.chamber_directions(K.PHI_SEP_SYMMETRIC),
                               np.deg2rad([90.0, -150.0, -30.0]), atol=1e-12)
    with pytest.raises(ValueError):
        K.chamber_directions(np.deg2rad(60.0))


@pytest.mark.parametrize("phi_sep", [K.PHI_SEP, K.PHI_SEP_SYMMETRIC, np.deg2rad(100.0)])
def test_single_chamber_bends_at_its_chamber_angle(phi_sep):
    dirs = K.chamber_directions(phi_sep)
    for i in range(3):
        for qi in (0.05, 0.7, np.deg2rad(92.3)):
            q = np.zeros(3)
            q[i] = qi
            theta, phi = K.actuator_to_configuration(q, phi_sep)
            assert np.isclose(theta, qi)  # Section 4.1: theta equals q_i
            assert np.isclose(_wrap(phi - dirs[i]), 0.0, atol=1e-12)
            # and the tip moves into that plane
            p = K.tip_transform_from_actuator(q, L_BODY, L_FOOT, L_CAP, phi_sep)[:3, 3]
            assert np.isclose(np.arctan2(p[1], p[0]), dirs[i], atol=1e-12)
            np.testing.assert_allclose(K.configuration_to_actuator(theta, phi, phi_sep), q,
                                       atol=1e-12)


def test_symmetric_120_reduces_to_planar_vector_sum():
    rng = np.random.default_rng(0)
    q = rng.uniform(0.0, 1.6, (500, 3))  # all three chambers active
    theta, phi = K.actuator_to_configuration(q, K.PHI_SEP_SYMMETRIC)
    a = np.deg2rad([90.0, 210.0, 330.0])
    v = q @ np.stack([np.cos(a), np.sin(a)], -1)
    np.testing.assert_allclose(theta, np.hypot(v[:, 0], v[:, 1]), atol=1e-12)
    np.testing.assert_allclose(_wrap(phi - np.arctan2(v[:, 1], v[:, 0])), 0.0, atol=1e-9)
    # equal pressure-induced angles cancel: no bending
    theta0, _ = K.actuator_to_configuration([0.8, 0.8, 0.8], K.PHI_SEP_SYMMETRIC)
    assert theta0 < 1e-7
    # removing the common mode changes nothing at 120 deg
    t2, p2 = K.actuator_to_configuration(K.remove_common_mode(q), K.PHI_SEP_SYMMETRIC)
    np.testing.assert_allclose(t2, theta, atol=1e-12)
    np.testing.assert_allclose(_wrap(p2 - phi), 0.0, atol=1e-9)


def test_eq8_as_printed_at_132_deg():
    c = np.cos(K.PHI_SEP)
    # pairs with chamber 1: the planar vector sum (the two planes are phi_sep apart)
    dirs = K.chamber_directions(K.PHI_SEP)
    for q in ([0.6, 0.3, 0.0], [0.4, 0.0, 0.9]):
        q = np.array(q)
        theta, phi = K.actuator_to_configuration(q)
        v = q @ np.stack([np.cos(dirs), np.sin(dirs)], -1)
        assert np.isclose(theta, np.hypot(*v))
        assert np.isclose(phi, np.arctan2(v[1], v[0]))
    # pair (2, 3): theta uses cos(phi_sep) as printed, not cos(360 deg - 2 phi_sep)
    theta, phi = K.actuator_to_configuration([0.0, 0.5, 0.5])
    assert np.isclose(theta, 0.5 * np.sqrt(2 + 2 * c))
    assert np.isclose(theta, 0.5 * 0.81346, atol=1e-5)
    assert np.isclose(phi, -np.pi / 2)  # midway between chambers 2 and 3
    planar = 0.5 * np.sqrt(2 + 2 * np.cos(2 * np.pi - 2 * K.PHI_SEP))
    assert not np.isclose(theta, planar, rtol=0.1)


def test_eq8_indefinite_with_three_chambers_above_120_deg():
    with pytest.raises(ValueError):
        K.actuator_to_configuration([0.5, 0.5, 0.5])
    theta, _ = K.actuator_to_configuration(K.remove_common_mode([0.5, 0.5, 0.5]))
    assert theta == 0.0
    q = K.remove_common_mode(np.array([0.9, 0.4, 0.6]))
    np.testing.assert_allclose(q, [0.5, 0.0, 0.2])


@pytest.mark.parametrize("phi_sep", [K.PHI_SEP, K.PHI_SEP_SYMMETRIC])
def test_inverse_of_forward_is_identity_for_two_chamber_inputs(phi_sep):
    rng = np.random.default_rng(1)
    q = rng.uniform(0.0, np.deg2rad(92.0), (3000, 3))
    q[np.arange(3000), rng.integers(0, 3, 3000)] = 0.0  # one chamber idle (every pair covered)
    theta, phi = K.actuator_to_configuration(q, phi_sep)
    np.testing.assert_allclose(K.configuration_to_actuator(theta, phi, phi_sep), q, atol=1e-10)


@pytest.mark.parametrize("phi_sep", [K.PHI_SEP, K.PHI_SEP_SYMMETRIC, np.deg2rad(150.0)])
def test_forward_of_inverse_is_identity(phi_sep):
    rng = np.random.default_rng(2)
    theta = rng.uniform(0.0, np.deg2rad(95.0), 3000)
    phi = rng.uniform(-np.pi, np.pi, 3000)
    q = K.configuration_to_actuator(theta, phi, phi_sep)
    assert np.all(q >= 0.0)
    assert np.all(np.sum(q > 0.0, axis=-1) <= 2)
    t2, p2 = K.actuator_to_configuration(q, phi_sep)
    np.testing.assert_allclose(t2, theta, atol=1e-12)
    np.testing.assert_allclose(_wrap(p2 - phi), 0.0, atol=1e-10)
    np.testing.assert_array_equal(K.configuration_to_actuator(0.0, 1.0, phi_sep), [0.0, 0.0, 0.0])


def test_tip_transform_equals_eq4_eq5_composition():
    rng = np.random.default_rng(3)
    for theta, phi in zip(rng.uniform(1e-3, 1.7, 50), rng.uniform(-np.pi, np.pi, 50)):
        r = L_BODY / theta
        p_cc = [r * (1 - np.cos(theta)), 0.0, r * np.sin(theta)]
        T_cc = _H(_Rz(phi)) @ _H(_Ry(theta), p_cc)  # eq. (5)
        T = _H(p=[0, 0, L_FOOT]) @ T_cc @ _H(p=[0, 0, L_CAP])  # eq. (4)
        np.testing.assert_allclose(K.tip_transform(theta, phi, L_BODY, L_FOOT, L_CAP), T, atol=1e-14)
        Tf = K.tip_transform(theta, phi, L_BODY, L_FOOT, L_CAP, torsion_free=True)
        np.testing.assert_allclose(Tf[:3, :3], _Rz(phi) @ _Ry(theta) @ _Rz(-phi), atol=1e-14)
        np.testing.assert_allclose(Tf[:3, 2:], T[:3, 2:], atol=1e-14)  # same tip axis and position


def test_tip_transform_straight_limit_and_arc_geometry():
    T0 = K.tip_transform(0.0, 0.3, L_BODY, L_FOOT, L_CAP)
    assert np.all(np.isfinite(T0))
    np.testing.assert_allclose(T0[:3, 3], [0, 0, L_FOOT + L_BODY + L_CAP], atol=1e-16)
    for eps in (1e-12, 1e-8, 1e-5):
        T = K.tip_transform(eps, 0.3, L_BODY, L_FOOT, L_CAP)
        radial = np.hypot(T[0, 3], T[1, 3])
        assert np.isclose(radial, L_CAP * eps + L_BODY * eps / 2, rtol=1e-4)
    # the body is an arc of length l_body: chord 2 r sin(theta/2)
    theta = 1.2
    T = K.tip_transform(theta, -0.4, L_BODY, L_FOOT, 0.0)
    chord = np.linalg.norm(T[:3, 3] - [0, 0, L_FOOT])
    assert np.isclose(chord, 2 * (L_BODY / theta) * np.sin(theta / 2))
    pts = K.centerline(theta, -0.4, L_BODY, L_FOOT, L_CAP, n_points=4001)
    arc = np.sum(np.linalg.norm(np.diff(pts[1:-1], axis=0), axis=1))
    assert np.isclose(arc, L_BODY, rtol=1e-7)
    np.testing.assert_allclose(pts[-1], K.tip_transform(theta, -0.4, L_BODY, L_FOOT, L_CAP)[:3, 3])
    assert np.isclose(np.linalg.norm(pts[-1] - pts[-2]), L_CAP)


def test_configuration_from_tip_rotation_round_trip():
    rng = np.random.default_rng(4)
    theta = rng.uniform(0.0, 3.0, 200)
    phi = rng.uniform(-np.pi, np.pi, 200)
    for tf in (False, True):
        R = K.tip_transform(theta, phi, L_BODY, L_FOOT, L_CAP, torsion_free=tf)[:, :3, :3]
        t2, p2 = K.configuration_from_tip_rotation(R)
        np.testing.assert_allclose(t2, theta, atol=1e-12)
        np.testing.assert_allclose(_wrap(p2 - phi), 0.0, atol=1e-9)
    # EM pose -> (theta, phi) -> actuator angles -> same pose
    q = np.array([np.deg2rad(35.0), 0.0, np.deg2rad(20.0)])
    T = K.tip_transform_from_actuator(q, L_BODY, L_FOOT, L_CAP)
    q2 = K.configuration_to_actuator(*K.configuration_from_tip_rotation(T[:3, :3]))
    np.testing.assert_allclose(q2, q, atol=1e-12)


def test_reported_workspace_magnitudes():
    """Section 5.2: single-chamber maxima 92.3, 90.4, 79.5 deg at 0.4 bar; the hexagon's other
    three vertices (two chambers at once) are 67.9-86.2 deg, below the single-chamber maxima."""
    dirs = K.chamber_directions()
    for i, qmax in enumerate(K.MAX_SINGLE_CHAMBER_ANGLE):
        q = np.zeros(3)
        q[i] = qmax
        T = K.tip_transform_from_actuator(q, L_BODY, L_FOOT, L_CAP)
        theta, phi = K.configuration_from_tip_rotation(T[:3, :3])
        assert np.isclose(theta, qmax) and np.isclose(_wrap(phi - dirs[i]), 0.0, atol=1e-12)
    # eq. (8) with two chambers at their maxima bends less than either alone, as measured
    for i, j in ((0, 1), (1, 2), (0, 2)):
        q = np.zeros(3)
        q[[i, j]] = K.MAX_SINGLE_CHAMBER_ANGLE[[i, j]]
        theta, _ = K.actuator_to_configuration(q)
        assert theta < min(K.MAX_SINGLE_CHAMBER_ANGLE[[i, j]])
        assert np.deg2rad(60.0) < theta < np.deg2rad(90.0)
