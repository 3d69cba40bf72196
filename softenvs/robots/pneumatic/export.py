"""Write the Menagerie-style MJCF files of models_xml/ from the RobotSpec defaults.

``python -m softenvs.robots.pneumatic.export`` regenerates ``models_xml/soft_pneumatic_2seg`` and
``models_xml/soft_pneumatic_1seg``; a test checks the committed files equal this output, so the
XML a person opens in MuJoCo's viewer is the model the package simulates.
"""

from __future__ import annotations

import sys
from pathlib import Path

from . import spec as pspec

ROOT = Path(__file__).resolve().parents[3] / "models_xml"

SCENE = """<mujoco model="{name} scene">
  <!-- Only includes the robot and adds a light, a floor (no contacts) and a side camera. -->
  <include file="robot.xml"/>
  <worldbody>
    <light name="key" pos="0.05 -0.3 0.3" dir="-0.1 1 -1"/>
    <geom name="floor" type="plane" size="0.3 0.3 0.01" pos="0 0 -0.08" rgba="0.85 0.85 0.85 1"
          contype="0" conaffinity="0"/>
    <camera name="side" pos="0.045 -0.22 0" xyaxes="1 0 0 0 0 1"/>
  </worldbody>
</mujoco>
"""


def robots() -> dict[str, pspec.RobotSpec]:
    return {"soft_pneumatic_2seg": pspec.RobotSpec(), "soft_pneumatic_1seg": pspec.one_segment()}


def robot_xml(robot: pspec.RobotSpec) -> str:
    return pspec.build_spec(robot, exported=True, scene=False).to_xml()


def write(root: Path = ROOT) -> list[Path]:
    out = []
    for name, robot in robots().items():
        d = root / name
        d.mkdir(parents=True, exist_ok=True)
        (d / "robot.xml").write_text(robot_xml(robot))
        (d / "scene.xml").write_text(SCENE.format(name=name))
        out += [d / "robot.xml", d / "scene.xml"]
    return out


if __name__ == "__main__":
    for p in write(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT):
        print(p)
