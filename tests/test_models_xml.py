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
