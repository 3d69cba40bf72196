"""Write models_xml/trunk_arm/ (robot.xml, scene.xml) from the RobotSpec defaults.

``python -m softenvs.robots.trunk_arm.export`` regenerates them; a test checks the committed files
equal this output, so the XML a person opens in MuJoCo's viewer is the model the package
simulates (controls there are limited to 0-120 kPa; the package leaves them unlimited).
"""

from __future__ import annotations

import sys
from pathlib import Path

from . import spec as tspec

ROOT = Path(__file__).resolve().parents[3] / "models_xml"
NAME = "trunk_arm"

SCENE = """<mujoco model="trunk_arm scene">
  <!-- Only includes the robot and adds a light, a floor (no contacts) and a side camera. -->
  <include file="robot.xml"/>
  <worldbody>
    <light name="key" pos="0.3 -0.6 0.9" dir="-0.3 0.6 -0.9"/>
    <geom name="floor" type="plane" size="0.6 0.6 0.01" pos="0 0 0" rgba="0.85 0.85 0.85 1"
          contype="0" conaffinity="0"/>
    <camera name="side" pos="0 -0.95 0.28" xyaxes="1 0 0 0 0 1"/>
  </worldbody>
</mujoco>
"""


def robot_xml(robot: tspec.RobotSpec | None = None) -> str:
    return tspec.build_spec(robot or tspec.RobotSpec(), exported=True, scene=False).to_xml()


def write(root: Path = ROOT) -> list[Path]:
    d = root / NAME
    d.mkdir(parents=True, exist_ok=True)
    (d / "robot.xml").write_text(robot_xml())
    (d / "scene.xml").write_text(SCENE)
    return [d / "robot.xml", d / "scene.xml"]


if __name__ == "__main__":
    for p in write(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT):
        print(p)
