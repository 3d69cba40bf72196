"""Analytic kinematics of the scissor DTPM, seed 002 eq. (1)-(8)."""

import numpy as np
import pytest

from softenvs.robots.scissor_dtpm import kinematics as K

PWM = np.arange(K.PWM_MIN, K.PWM_MAX + 1)  # every integer command, 601 values
P1, P2 = np.meshgrid(PWM, PWM, indexing="ij")
T1, T2 = K.pwm_to_angle(P1), K.pwm_to_angle(P2)


def test_pwm_conversion_eq8():
    assert np.isclose(np.rad2deg(K.pwm_to_angle(1100)), 65.0)
    assert np.isclose(np.rad2deg(K.pwm_to_angle(1700)), 5.0)
    assert np.isclose(K.pwm_to_angle(1750), 0.0)
    assert np.isclose(K.pwm_to_angle(K.PWM_MIN), K.ANGLE_MAX)
    assert np.isclose(K.pwm_to_angle(K.PWM_MAX), K.ANGLE_MIN)
    # 10 pwm units per degree, decreasing
    assert np.isclose(K.pwm_to_angle(1400) - K.pwm_to_angle(1410), np.deg2rad(1.0))
    np.testing.assert_allclose(K.angle_to_pwm(K.pwm_to_angle(PWM)), PWM, atol=1e-9)


def test_fk_matches_closed_form_and_platform_translates():
    b1, b2 = K.platform_joints(T1, T2)
    k = K.N_SEGMENTS * K.L0 / 2
    np.testing.assert_allclose(b1[..., 0], k * (np.cos(T2) - np.cos(T1)), atol=1e-12)
    np.testing.assert_allclose(b1[..., 1], k * (np.sin(T1) + np.sin(T2)), atol=1e-12)
    # B1B2 keeps length l1 and stays parallel to A1A2: pure translation (Section II-A)
    np.testing.assert_allclose(b2 - b1, np.broadcast_to([K.L1, 0.0], b1.shape), atol=1e-12)
    np.testing.assert_allclose(K.forward_kinematics(T1, T2, "center"), (b1 + b2) / 2, atol=1e-12)
    # symmetric joint angles put B1B2's midpoint on the symmetry axis x = l1/2
    c = K.forward_kinematics(np.deg2rad(40.0), np.deg2rad(40.0), "center")
    assert np.isclose(c[0], K.L1 / 2)


@pytest.mark.parametrize("point", ["B1", "B2", "center"])
def test_ik_fk_round_trip_over_whole_pwm_range(point):
    xy = K.forward_kinematics(T1, T2, point)
    t1, t2 = K.inverse_kinematics(xy[..., 0], xy[..., 1], point)
    assert np.max(np.abs(t1 - T1)) < 1e-12
    assert np.max(np.abs(t2 - T2)) < 1e-12
    p1, p2 = K.angle_to_pwm(t1), K.angle_to_pwm(t2)
    np.testing.assert_array_equal(np.rint(p1), P1)
    np.testing.assert_array_equal(np.rint(p2), P2)


def test_fk_ik_round_trip_on_workspace_points():
    rng = np.random.default_rng(0)
    span = K.N_SEGMENTS * K.L0
    r = span * rng.uniform(0.05, 0.99, 500)
    a = rng.uniform(0.02, np.pi - 0.02, 500)
    x, y = r * np.cos(a), r * np.sin(a)
    t1, t2 = K.inverse_kinematics(x, y)
    assert np.all(t1 + t2 <= np.pi + 1e-12)  # the beta >= 0 branch
    np.testing.assert_allclose(K.forward_kinematics(t1, t2), np.stack([x, y], -1), atol=1e-10)


def test_fk_is_two_to_one_and_ik_picks_beta_positive_branch():
    t1, t2 = np.deg2rad(30.0), np.deg2rad(50.0)
    mirror = (np.pi - t2, np.pi - t1)  # beta -> -beta
    np.testing.assert_allclose(K.forward_kinematics(*mirror), K.forward_kinematics(t1, t2),
                               atol=1e-12)
    xy = K.forward_kinematics(*mirror)
    np.testing.assert_allclose(K.inverse_kinematics(*xy), (t1, t2), atol=1e-12)


def test_ik_rejects_unreachable_targets():
    span = K.N_SEGMENTS * K.L0
    with pytest.raises(ValueError):
        K.inverse_kinematics(0.0, 1.01 * span)
    with pytest.raises(ValueError):
        K.inverse_kinematics(0.1, -0.1)
    with pytest.raises(ValueError):
        K.forward_kinematics(0.1, 0.1, point="tip")


def test_jacobian_equals_finite_differences_of_fk():
    rng = np.random.default_rng(1)
    t1 = rng.uniform(K.PAPER_ANGLE_MIN, K.PAPER_ANGLE_MAX, 200)
    t2 = rng.uniform(K.PAPER_ANGLE_MIN, K.PAPER_ANGLE_MAX, 200)
    h = 1e-6
    for point in ("B1", "B2", "center"):
        d1 = (K.forward_kinematics(t1 + h, t2, point) - K.forward_kinematics(t1 - h, t2, point)) / (2 * h)
        d2 = (K.forward_kinematics(t1, t2 + h, point) - K.forward_kinematics(t1, t2 - h, point)) / (2 * h)
        fd = np.stack([d1, d2], axis=-1)  # (..., 2 outputs, 2 inputs)
        np.testing.assert_allclose(K.jacobian(t1, t2), fd, atol=1e-8)


def test_paper_jacobian_determinant_and_manipulability_eq5_to_eq7():
    rng = np.random.default_rng(2)
    t1 = rng.uniform(K.PAPER_ANGLE_MIN, K.PAPER_ANGLE_MAX, 100)
    t2 = rng.uniform(K.PAPER_ANGLE_MIN, K.PAPER_ANGLE_MAX, 100)
    Ja = K.paper_jacobian(t1, t2)
    assert Ja.shape == (100, 4, 4)
    # spot-check the transcription of eq. (5)
    n, m = K.N_SEGMENTS, K.M_SEGMENTS
    assert np.isclose(Ja[0, 1, 0], (1 - m) * np.sin(t1[0]))
    assert np.isclose(Ja[0, 1, 1], -(1 + m) * np.sin(t2[0]))
    assert np.isclose(Ja[0, 0, 2], -n * (np.sin(t1[0]) + np.sin(t2[0])) / 2)
    np.testing.assert_allclose(np.linalg.det(Ja), K.paper_jacobian_determinant(t1, t2), rtol=1e-10)
    w_direct = np.sqrt(np.linalg.det(Ja @ np.swapaxes(Ja, -1, -2)))
    np.testing.assert_allclose(K.manipulability(Ja), w_direct, rtol=1e-10)
    np.testing.assert_allclose(K.paper_manipulability(t1, t2), w_direct, rtol=1e-10)
    J = K.jacobian(t1, t2)
    w_fk = np.sqrt(np.linalg.det(J @ np.swapaxes(J, -1, -2)))
    np.testing.assert_allclose(K.manipulability(J), w_fk, rtol=1e-10)
    np.testing.assert_allclose(K.fk_manipulability(t1, t2), w_fk, rtol=1e-10)
    # non-square J: eq. (7) is the product of the singular values
    Jr = Ja[:, :2, :]
    np.testing.assert_allclose(K.manipulability(Jr), np.prod(np.linalg.svd(Jr)[1], -1), rtol=1e-10)


def test_singularities_eq6_and_of_the_fk_jacobian():
    # eq. (6): singular when a joint angle is 0 or pi
    assert np.isclose(K.paper_jacobian_determinant(0.0, 1.0), 0.0)
    assert np.isclose(K.paper_jacobian_determinant(1.0, np.pi), 0.0)
    # FK Jacobian: singular when the scissors are fully stretched, theta1 + theta2 = pi
    assert abs(np.linalg.det(K.jacobian(0.7, np.pi - 0.7))) < 1e-12
    assert np.isclose(np.hypot(*K.forward_kinematics(0.7, np.pi - 0.7)), K.N_SEGMENTS * K.L0)


def test_manipulability_falls_toward_folded_configurations():
    w_paper = K.paper_manipulability(T1, T2)
    w_fk = K.fk_manipulability(T1, T2)
    for w in (w_paper, w_fk):
        i, j = np.unravel_index(np.argmin(w), w.shape)
        assert (P1[i, j], P2[i, j]) == (K.PWM_MAX, K.PWM_MAX)  # both at 5 deg: folded
        assert w.min() < 0.25 * w.max()
    diag = K.pwm_to_angle(PWM[::-1])  # 5 deg -> 65 deg, folded -> deployed
    assert np.all(np.diff(K.paper_manipulability(diag, diag)) > 0)
    wd = K.fk_manipulability(diag, diag)
    unfold = diag <= np.pi / 4  # sin(2 theta) rises until theta1 + theta2 = 90 deg
    assert np.all(np.diff(wd[unfold]) > 0)
    # with one joint held, folding the other lowers the paper's w as well
    assert np.all(np.diff(K.paper_manipulability(diag, np.deg2rad(30.0))) > 0)


def test_workspace_magnitudes_against_the_paper():
    """Figures 2, 3, 10 and 11 are images missing from the seed text; the numbers it does give
    are the span n*l0, the servo range [5, 65] deg (Section II-C), and the targets of Section IV-A:
    triangle T1 with vertices (-3, 1100), (397, 1100), (197, 1300) mm and circle T2 of radius
    200 mm about (197, 1100) mm (plotted in Figs. 10 and 11), read as the platform midpoint."""
    xy = K.forward_kinematics(T1, T2, "center")
    y = xy[..., 1]
    span = K.N_SEGMENTS * K.L0
    assert np.isclose(span, 1.596)  # long span when deployed
    assert np.isclose(y.min(), span * np.sin(np.deg2rad(5.0)))  # 0.139 m folded
    assert np.isclose(y.max(), span * np.sin(np.deg2rad(65.0)))  # 1.446 m at 65 deg
    assert 0.13 < y.min() < 0.15 and 1.40 < y.max() < 1.50
    x = xy[..., 0] - K.L1 / 2
    assert 0.40 < x.max() < 0.50 and np.isclose(x.min(), -x.max())

    s = np.linspace(0.0, 1.0, 34)[:, None]
    v = np.array([[-0.003, 1.100], [0.397, 1.100], [0.197, 1.300]])
    tri = np.concatenate([(1 - s) * v[k] + s * v[(k + 1) % 3] for k in range(3)])
    a = np.linspace(0.0, 2 * np.pi, 100)
    circ = np.stack([0.197 + 0.2 * np.cos(a), 1.1 + 0.2 * np.sin(a)], -1)
    for pts in (tri, circ):
        t1, t2 = K.inverse_kinematics(pts[:, 0], pts[:, 1], "center")
        for t in (t1, t2):
            assert np.all(t >= K.ANGLE_MIN) and np.all(t <= K.ANGLE_MAX)
        pwm = K.angle_to_pwm(np.concatenate([t1, t2]))
        assert np.all((pwm >= K.PWM_MIN) & (pwm <= K.PWM_MAX))
    # read as B1 instead, the vertex (397, 1100) mm would need theta1 = 67 deg > 65 deg
    t1, _ = K.inverse_kinematics(0.397, 1.100, "B1")
    assert np.rad2deg(t1) > 65.0
