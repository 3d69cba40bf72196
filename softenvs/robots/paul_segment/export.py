"""Write models_xml/paul_segment/ (robot.xml, scene.xml) from the RobotSpec defaults.

``python -m softenvs.robots.paul_segment.export`` regenerates the files; a test checks the
committed robot.xml equals this output, so the XML opened in MuJoCo's viewer is the model the
package simulates (without payload segments, which the ``payload`` effect adds at build time).
"""

from __future__ import annotations

from pathlib import Path

from ..menagerie import ROOT, add_home, main, scene_xml, write_folder
from . import spec as pspec

NAME = "paul_segment"

SCENE = scene_xml('paul_segment', '0.1 -0.6 0.9|-0.1 0.6 -0.8', '0.5 0.5 0.01', '0', '0 -0.75 0.3')


def robot_xml(robot: pspec.RobotSpec | None = None) -> str:
    return add_home(pspec.build_spec(robot or pspec.RobotSpec(), exported=True, scene=False)).to_xml()


def write(root: Path = ROOT) -> list[Path]:
    return write_folder(root, NAME, robot_xml(), SCENE)


if __name__ == "__main__":
    main(write)
