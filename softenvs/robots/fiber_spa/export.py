"""Write the Menagerie-style MJCF files of models_xml/fiber_spa from the FiberSPA RobotSpec.

``python -m softenvs.robots.fiber_spa.export`` regenerates ``models_xml/fiber_spa/robot.xml`` and
``scene.xml`` with the flagship's mjSpec builder (softenvs/robots/pneumatic/spec.py); a test
checks the committed files equal this output, so the XML opened in MuJoCo's viewer is the model
the package simulates (nominal, no effects; ctrl = chamber pressure in bar, 0-0.4 bar).
"""

from __future__ import annotations

from pathlib import Path

from ..menagerie import ROOT, add_home, main, scene_xml, write_folder
from ..pneumatic import spec as pspec
from . import spec as fspec

NAME = "fiber_spa"

SCENE = scene_xml('fiber_spa', '0.05 -0.3 0.3|-0.1 1 -1', '0.3 0.3 0.01', '-0.08', '0.045 -0.22 0',
                  note='The module hangs tip-down from its base at the origin; the camera is the one the env renders with.')


def robot_xml(robot=None) -> str:
    robot = robot if robot is not None else fspec.fiber_spa_robot()
    return add_home(pspec.build_spec(robot, exported=True, scene=False)).to_xml()


def write(root: Path = ROOT) -> list[Path]:
    return write_folder(root, NAME, robot_xml(), SCENE)


if __name__ == "__main__":
    main(write)
