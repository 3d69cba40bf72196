"""Write models_xml/trunk_arm/ (robot.xml, scene.xml) from the RobotSpec defaults.

``python -m softenvs.robots.trunk_arm.export`` regenerates them; a test checks the committed files
equal this output, so the XML a person opens in MuJoCo's viewer is the model the package
simulates (controls there are limited to 0-120 kPa; the package leaves them unlimited).
"""

from __future__ import annotations

from pathlib import Path

from ..menagerie import ROOT, add_home, main, scene_xml, write_folder
from . import spec as tspec

NAME = "trunk_arm"

SCENE = scene_xml('trunk_arm', '0.3 -0.6 0.9|-0.3 0.6 -0.9', '0.6 0.6 0.01', '0', '0 -0.95 0.28')


def robot_xml(robot: tspec.RobotSpec | None = None) -> str:
    return add_home(tspec.build_spec(robot or tspec.RobotSpec(), exported=True, scene=False)).to_xml()


def write(root: Path = ROOT) -> list[Path]:
    return write_folder(root, NAME, robot_xml(), SCENE)


if __name__ == "__main__":
    main(write)
