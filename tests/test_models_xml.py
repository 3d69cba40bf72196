"""models_xml/: the committed MJCF equals the builder's, loads, and runs without warnings."""

from pathlib import Path

import mujoco
import numpy as np
import pytest

from softenvs.robots.pneumatic import export

ROOT = Path(__file__).resolve().parents[1] / "models_xml"
SCENES = sorted(ROOT.glob("*/scene.xml"))


def test_every_robot_folder_is_menagerie_style():
    assert SCENES, "no scenes found"
    for scene in SCENES:
        for f in ("robot.xml", "README.md", "LICENSE"):
            assert (scene.parent / f).is_file(), f"{scene.parent.name} lacks {f}"


@pytest.mark.parametrize("name,robot", list(export.robots().items()))
def test_committed_xml_is_the_builders_output(name, robot):
    assert (ROOT / name / "robot.xml").read_text() == export.robot_xml(robot), (
        "models_xml is stale: run python -m softenvs.robots.pneumatic.export")


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: p.parent.name)
def test_scene_runs_a_second_of_noisy_commands_without_warnings(scene):
    m = mujoco.MjModel.from_xml_path(str(scene))
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    for i in range(int(1.0 / m.opt.timestep)):
        if i % 20 == 0:
            d.ctrl[:] = np.clip(rng.uniform(lo, hi) + rng.normal(0, 0.1, m.nu), lo, hi)
        mujoco.mj_step(m, d)
    assert not d.warning.number.any(), d.warning.number
    assert np.all(np.isfinite(d.qpos))
    if scene.parent.name.startswith("soft_pneumatic"):  # the flagship's EM sensor sites
        for s in ("base_sensor", "seg1_tip"):
            assert m.site(s).id >= 0
        assert m.sensor("seg1_tip_pos").type == mujoco.mjtSensor.mjSENS_FRAMEPOS


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: p.parent.name)
def test_home_keyframe_is_a_rest_pose(scene):
    """Menagerie's ``home`` key: starting there at its command the robot stays put (a static
    equilibrium under gravity), and it is not qpos0 where forces are out of balance there."""
    m = mujoco.MjModel.from_xml_path(str(scene))
    d = mujoco.MjData(m)
    key = m.key("home").id
    mujoco.mj_resetDataKeyframe(m, d, key)
    home = d.qpos.copy()
    for _ in range(int(0.5 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    assert np.abs(d.qpos - home).max() < 1e-4, np.abs(d.qpos - home).max()
    assert np.abs(d.qvel).max() < 1e-3
    if m.neq == 0:  # where gravity bends the straight pose (a horizontal mount), home sags
        mujoco.mj_resetDataKeyframe(m, d, key)
        d.qpos[:] = m.qpos0
        mujoco.mj_forward(m, d)
        if np.abs(d.qfrc_passive + d.qfrc_actuator - d.qfrc_bias).max() > 1e-9:
            assert np.abs(home - m.qpos0).max() > 1e-6


def test_model_licences_agree_with_the_root_licence():
    root = (ROOT.parent / "LICENSE").read_text()
    assert root.startswith("MIT License")
    for scene in SCENES:
        assert (scene.parent / "LICENSE").read_text() == root, scene.parent.name
