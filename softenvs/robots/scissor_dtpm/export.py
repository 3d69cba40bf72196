"""Write the Menagerie-style MJCF of models_xml/scissor_dtpm from the RobotSpec defaults.

``python -m softenvs.robots.scissor_dtpm.export`` regenerates ``models_xml/scissor_dtpm``
(robot.xml: the nominal mechanism, rigid links, no play, no load; scene.xml: robot + light, floor
and the "side" camera); a test checks the committed files equal this output.
"""

from __future__ import annotations

import sys
from pathlib import Path

from . import spec as dspec

ROOT = Path(__file__).resolve().parents[3] / "models_xml"
NAME = "scissor_dtpm"

SCENE = """<mujoco model="scissor_dtpm scene">
  <!-- Only includes the robot and adds a light, a floor (no contacts) and a side camera. -->
  <include file="robot.xml"/>
  <worldbody>
    <light name="key" pos="0.1 -2 2.5" dir="0 0.6 -0.8"/>
    <geom name="floor" type="plane" size="2 2 0.01" pos="0 0 -0.05" rgba="0.85 0.85 0.85 1"
          contype="0" conaffinity="0"/>
    <camera name="side" pos="0.091 -3.2 0.75" xyaxes="1 0 0 0 0 1"/>
  </worldbody>
</mujoco>
"""


def robot_xml(robot: dspec.RobotSpec | None = None) -> str:
    return dspec.build_spec(robot or dspec.RobotSpec(), exported=True, scene=False).to_xml()


def write(root: Path = ROOT) -> list[Path]:
    d = root / NAME
    d.mkdir(parents=True, exist_ok=True)
    (d / "robot.xml").write_text(robot_xml())
    (d / "scene.xml").write_text(SCENE)
    return [d / "robot.xml", d / "scene.xml"]


if __name__ == "__main__":
    for p in write(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT):
        print(p)
