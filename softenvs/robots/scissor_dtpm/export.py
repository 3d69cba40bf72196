"""Write the Menagerie-style MJCF of models_xml/scissor_dtpm from the RobotSpec defaults.

``python -m softenvs.robots.scissor_dtpm.export`` regenerates ``models_xml/scissor_dtpm``
(robot.xml: the nominal mechanism, rigid links, no play, no load; scene.xml: robot + light, floor
and the "side" camera); a test checks the committed files equal this output.
"""

from __future__ import annotations

from pathlib import Path

from ..menagerie import ROOT, add_home, main, scene_xml, write_folder
from . import spec as dspec

NAME = "scissor_dtpm"

SCENE = scene_xml('scissor_dtpm', '0.1 -2 2.5|0 0.6 -0.8', '2 2 0.01', '-0.05', '0.091 -3.2 0.75')


def robot_xml(robot: dspec.RobotSpec | None = None) -> str:
    robot = robot or dspec.RobotSpec()
    # home: the servos at theta_ref (the reset pose), at rest under gravity
    return add_home(dspec.build_spec(robot, exported=True, scene=False), robot.theta_ref).to_xml()


def write(root: Path = ROOT) -> list[Path]:
    return write_folder(root, NAME, robot_xml(), SCENE)


if __name__ == "__main__":
    main(write)
