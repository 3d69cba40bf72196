"""Write models_xml/paul_segment/ (robot.xml, scene.xml) from the RobotSpec defaults.

``python -m softenvs.robots.paul_segment.export`` regenerates the files; a test checks the
committed robot.xml equals this output, so the XML opened in MuJoCo's viewer is the model the
package simulates (without payload segments, which the ``payload`` effect adds at build time).
"""

from __future__ import annotations

import sys
from pathlib import Path

from . import spec as pspec

ROOT = Path(__file__).resolve().parents[3] / "models_xml"
NAME = "paul_segment"

SCENE = """<mujoco model="paul_segment scene">
  <!-- Only includes the robot and adds a light, a floor (no contacts) and a side camera. -->
  <include file="robot.xml"/>
  <worldbody>
    <light name="key" pos="0.1 -0.6 0.9" dir="-0.1 0.6 -0.8"/>
    <geom name="floor" type="plane" size="0.5 0.5 0.01" pos="0 0 0" rgba="0.85 0.85 0.85 1"
          contype="0" conaffinity="0"/>
    <camera name="side" pos="0 -0.75 0.3" xyaxes="1 0 0 0 0 1"/>
  </worldbody>
</mujoco>
"""


def robot_xml(robot: pspec.RobotSpec | None = None) -> str:
    return pspec.build_spec(robot or pspec.RobotSpec(), exported=True, scene=False).to_xml()


def write(root: Path = ROOT) -> list[Path]:
    d = root / NAME
    d.mkdir(parents=True, exist_ok=True)
    (d / "robot.xml").write_text(robot_xml())
    (d / "scene.xml").write_text(SCENE)
    return [d / "robot.xml", d / "scene.xml"]


if __name__ == "__main__":
    for p in write(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT):
        print(p)
