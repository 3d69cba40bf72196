"""Rig files: the shipped ones, every schema error as one line naming file and key, model files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from softenvs.hw.backend import HardwareBackend, robot_for_rig
from softenvs.hw.errors import RigError
from softenvs.hw.rig import load_rig, rig_from_mapping
from softenvs.robots.pneumatic import spec as pspec

from .hw_helpers import rig_doc, write_yaml

RIGS = Path(__file__).resolve().parents[2] / "hw_bridge" / "rigs"


def test_shipped_rigs_parse_with_roles_and_settle():
    korn = load_rig(RIGS / "korn2026.yaml")
    assert korn.roles == ("proximal_tip", "distal_tip") and korn.handles() == ["0B", "0C", "0A"]
    assert korn.regulator.port == "/dev/ttyACM0" and korn.settle.hold_s == 2.0 and korn.env == "SoftPneumatic2Seg-v0"
    assert korn.emulate.firmware_max_bar == (1.8,) * 6
    fiber = load_rig(RIGS / "fiberspa.yaml")
    assert fiber.tracker.base is None and fiber.roles == ("distal_tip",) and fiber.limits.max_bar == (0.4,) * 3
    robot, meas = robot_for_rig(fiber)
    assert robot.n_segments == 1 and meas.noise_m == 0.0


def test_defaults_relative_paths_and_numeric_handles(tmp_path):
    doc = rig_doc(record={"path": "logs/run.csv", "sample_period_s": 0.5}, model="m.yaml")
    doc["tracker"]["tips"] = {"proximal_tip": 10, "distal_tip": "0a"}  # YAML reads an unquoted 10 as an int
    rig = rig_from_mapping(doc, tmp_path / "sub" / "rig.yaml")
    assert rig.tracker.tips == {"proximal_tip": "10", "distal_tip": "0A"}
    assert rig.record.path == (tmp_path / "sub" / "logs" / "run.csv").resolve()
    assert rig.model == (tmp_path / "sub" / "m.yaml").resolve()
    assert rig.regulator.baudrate == 115200 and rig.tracker.baudrate == 9600 and rig.tracker.missing_retries == 3


@pytest.mark.parametrize("edit, words", [
    ({"regulator": None}, "regulator: must be a mapping, got NoneType"),
    ({"tracker": {"tips": None}}, "tracker.tips: must be a mapping"),
    ({"regulator": {"port": "/dev/x", "channels": 6, "min_bar": 0, "max_bar": 1.6, "speed": 1}}, "unknown key"),
    ({"regulator": {"port": "", "channels": 6, "min_bar": 0, "max_bar": 1.6}}, "regulator.port: must be a non-empty"),
    ({"regulator": {"port": "/dev/x", "channels": 6, "min_bar": 0, "max_bar": 0}}, "must be below"),
    ({"regulator": {"port": "/dev/x", "channels": 3, "min_bar": 0, "max_bar": 1.6}}, "regulator.channels: 3 channels"),
    ({"regulator": {"timeout_s": -1}}, "regulator.timeout_s: must be positive"),
    ({"tracker": {"base": "ZZ"}}, "tracker.base: must be an Aurora port handle"),
    ({"tracker": {"base": "0A"}}, "must be different sensors"),
    ({"tracker": {"tips": {"proximal_tip": "0C"}}}, "tracker.tips: needs the roles"),
    ({"tracker": {"tips": {"elbow": "0C"}}}, "unknown key(s) ['elbow']"),
    ({"tracker": {"missing_retries": -1}}, "missing_retries: must be an integer"),
    ({"settle": {"rest_s": -1}}, "settle.rest_s: must be at least 0"),
    ({"settle": {"hold": 2}}, "settle: unknown key"),
    ({"env": "TrunkArm-v0"}, "rig.env: must be one of"),
    ({"env": "SoftPneumatic1Seg-v0"}, "has 1 tip sensor"),
    ({"record": {"sample_period_s": 0.5}}, "record: lacks ['path']"),
    ({"emulate": {"firmware_max_bar": 1.0}}, "below the rig's max_bar"),
    ({"emulate": {"base_quat_wxyz": [0, 0, 0, 0]}}, "unit quaternion"),
    ({"colour": "red"}, "rig: unknown key"),
])
def test_bad_rig_files_raise_one_line_naming_file_and_key(tmp_path, edit, words):
    path = write_yaml(tmp_path / "bad.yaml", rig_doc(**edit))
    with pytest.raises(RigError) as info:
        load_rig(path)
    msg = str(info.value)
    assert words in msg and str(path) in msg and "\n" not in msg


def test_unreadable_rig_files(tmp_path):
    with pytest.raises(RigError, match="cannot read rig file"):
        load_rig(tmp_path / "absent.yaml")
    (tmp_path / "broken.yaml").write_text("regulator: {port: 1\n")
    with pytest.raises(RigError, match="not valid YAML"):
        load_rig(tmp_path / "broken.yaml")


def test_rig_model_file_sets_the_nominal_robot_and_mounting(emulated_rig, tmp_path):
    from softenvs.modelfile import save_model
    from softenvs.sim.simulator import Measurement

    robot = pspec.RobotSpec().replace_segment(1, EI=4.0e-4)
    model = tmp_path / "fitted.yaml"
    save_model(model, "SoftPneumatic2Seg-v0", robot, Measurement(np.array([0.02, -0.01, 0.0]), np.zeros(3)), [])
    emu, rig = emulated_rig(model=str(model))
    with HardwareBackend.from_rig(rig, pspec.RobotSpec()) as hw:
        assert hw.robot.segments[1].EI == 4.0e-4
        assert hw.measurement.noise_m == 0.0 and hw.measurement.translation_m[0] == 0.02
    with pytest.raises(RigError, match="2-segment robot, the env's has 1"):
        robot_for_rig(load_rig(rig), pspec.one_segment())
