"""Write the Menagerie-style MJCF files of models_xml/fiber_spa from the FiberSPA RobotSpec.

``python -m softenvs.robots.fiber_spa.export`` regenerates ``models_xml/fiber_spa/robot.xml`` and
``scene.xml`` with the flagship's mjSpec builder (softenvs/robots/pneumatic/spec.py); a test
checks the committed files equal this output, so the XML opened in MuJoCo's viewer is the model
the package simulates (nominal, no effects; ctrl = chamber pressure in bar, 0-0.4 bar).
"""

from __future__ import annotations

import sys
from pathlib import Path

from ..pneumatic import spec as pspec
from . import spec as fspec

ROOT = Path(__file__).resolve().parents[3] / "models_xml"
NAME = "fiber_spa"

SCENE = """<mujoco model="fiber_spa scene">
  <!-- Only includes the robot and adds a light, a floor (no contacts) and a side camera. -->
  <!-- The module hangs tip-down from its base at the origin; the camera is the one the env renders with. -->
  <include file="robot.xml"/>
  <worldbody>
    <light name="key" pos="0.05 -0.3 0.3" dir="-0.1 1 -1"/>
    <geom name="floor" type="plane" size="0.3 0.3 0.01" pos="0 0 -0.08" rgba="0.85 0.85 0.85 1"
          contype="0" conaffinity="0"/>
    <camera name="side" pos="0.045 -0.22 0" xyaxes="1 0 0 0 0 1"/>
  </worldbody>
</mujoco>
"""


def robot_xml(robot=None) -> str:
    robot = robot if robot is not None else fspec.fiber_spa_robot()
    return pspec.build_spec(robot, exported=True, scene=False).to_xml()


def write(root: Path = ROOT) -> list[Path]:
    d = root / NAME
    d.mkdir(parents=True, exist_ok=True)
    (d / "robot.xml").write_text(robot_xml())
    (d / "scene.xml").write_text(SCENE)
    return [d / "robot.xml", d / "scene.xml"]


if __name__ == "__main__":
    for p in write(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT):
        print(p)
