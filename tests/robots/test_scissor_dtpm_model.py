"""ScissorDTPM-v0 model: the MJCF, its mobility, and the analytic kinematics of seed 002
(eq. (1)-(7)) against the simulator with every effect off."""

from pathlib import Path

import mujoco
import numpy as np
import pytest

from softenvs.robots.scissor_dtpm import export, spec as S, kinematics as K
from softenvs.robots.scissor_dtpm.sim import ScissorSim

ROOT = Path(__file__).resolve().parents[2] / "models_xml" / "scissor_dtpm"
PWM_GRID = np.linspace(K.PWM_MIN, K.PWM_MAX, 5)


def test_committed_xml_is_the_builders_output():
    assert (ROOT / "robot.xml").read_text() == export.robot_xml(), (
        "models_xml/scissor_dtpm is stale: run python -m softenvs.robots.scissor_dtpm.export")
    assert (ROOT / "scene.xml").read_text() == export.SCENE
    m = mujoco.MjModel.from_xml_path(str(ROOT / "scene.xml"))
    assert m.camera("side").id >= 0 and m.nu == 2


@pytest.mark.parametrize("opts", [S.ModelOptions(), S.ModelOptions(flex_EI=12.0, play_rad=0.04)],
                         ids=["nominal", "flex+play"])
def test_closed_loops_leave_two_dof_plus_the_effects_freedoms(opts):
    """Rank of the closure Jacobian: the rigid mechanism keeps 2 DOF (the servos; C1C2's rows are
    redundant once the platform is level); play hinges add one DOF each, flex hinges one each
    less the one C1C2 then takes away (with flexible limbs C1C2 is no longer redundant)."""
    sim = ScissorSim(S.RobotSpec())
    sim_model = S.build_model(S.RobotSpec(), opts)
    from softenvs.robots.scissor_dtpm.statics import StaticSolver
    st = StaticSolver(sim_model, mujoco.MjData(sim_model))
    _, h, J = st.evaluate(sim_model.qpos0, np.array(S.RobotSpec().theta_ref))
    assert np.abs(h).max() < 1e-12  # the built configuration closes every loop
    mobility = sim_model.nv - np.linalg.matrix_rank(J, 1e-9)
    n_flex = sum(sim_model.joint(j).name.endswith("_flex") for j in range(sim_model.njnt))
    n_play = sum(sim_model.joint(j).name.startswith("play") for j in range(sim_model.njnt))
    assert mobility == 2 + n_play + (n_flex - 1 if n_flex else 0)
    assert sim.model.nv == 31


def _sim_xy(sim, pwm):
    sim.command(pwm)
    sim.solve_static()
    return sim.platform_position()


def test_forward_kinematics_matches_the_nominal_simulator():
    robot = S.RobotSpec()
    sim = ScissorSim(robot)
    sim0 = ScissorSim(robot.replace(gravity=0.0))
    err, err0 = [], []
    for p1 in PWM_GRID:
        for p2 in PWM_GRID:
            t = K.pwm_to_angle([p1, p2])
            fk = K.forward_kinematics(t[0], t[1], "center")
            err.append(_sim_xy(sim, [p1, p2]) - fk)
            err0.append(_sim_xy(sim0, [p1, p2]) - fk)
    assert np.abs(err0).max() < 1e-6  # geometry: exact without load
    assert np.abs(err).max() < 5e-4  # gravity: only the stiff servos' droop (kp = 2e4 N m/rad)


def test_inverse_kinematics_drives_the_simulator_to_the_target():
    sim = ScissorSim(S.RobotSpec())
    for target in ([0.197, 1.100], [-0.003, 1.100], [0.397, 1.100], [0.197, 1.300]):  # seed T1
        t1, t2 = K.inverse_kinematics(*target, point="center")
        xy = _sim_xy(sim, K.angle_to_pwm([t1, t2]))
        assert np.linalg.norm(xy - target) < 5e-4


def test_jacobian_and_manipulability_match_simulator_finite_differences():
    sim = ScissorSim(S.RobotSpec().replace(gravity=0.0))
    for t in np.deg2rad([[10.0, 20.0], [35.0, 35.0], [60.0, 15.0]]):
        h = np.deg2rad(0.5)
        cols = []
        for k in range(2):
            dp = np.zeros(2)
            dp[k] = h
            up = _sim_xy(sim, K.angle_to_pwm(t + dp))
            dn = _sim_xy(sim, K.angle_to_pwm(t - dp))
            cols.append((up - dn) / (2 * h))
        J_sim = np.stack(cols, axis=-1)
        np.testing.assert_allclose(J_sim, K.jacobian(*t), rtol=1e-4, atol=1e-6)
        assert K.manipulability(J_sim) == pytest.approx(K.fk_manipulability(*t), rel=1e-3)
    # folded configurations have the lower manipulability, in the simulator too
    w = [K.manipulability(K.jacobian(a, a)) for a in np.deg2rad([5.0, 35.0])]
    assert w[0] < w[1]


def test_builder_rejects_bad_geometry():
    with pytest.raises(ValueError):
        S.RobotSpec(n=13)
    with pytest.raises(ValueError):
        S.RobotSpec(m=14)
