"""Write the Menagerie-style MJCF files of models_xml/ from the RobotSpec defaults.

``python -m softenvs.robots.pneumatic.export`` regenerates ``models_xml/soft_pneumatic_2seg`` and
``models_xml/soft_pneumatic_1seg``; a test checks the committed files equal this output, so the
XML a person opens in MuJoCo's viewer is the model the package simulates.
"""

from __future__ import annotations

from pathlib import Path

from ..menagerie import ROOT, add_home, main, scene_xml, write_folder
from . import spec as pspec




def robots() -> dict[str, pspec.RobotSpec]:
    return {"soft_pneumatic_2seg": pspec.RobotSpec(), "soft_pneumatic_1seg": pspec.one_segment()}


def robot_xml(robot: pspec.RobotSpec) -> str:
    return add_home(pspec.build_spec(robot, exported=True, scene=False)).to_xml()


def write(root: Path = ROOT) -> list[Path]:
    out = []
    for name, robot in robots().items():
        scene = scene_xml(name, "0.05 -0.3 0.3|-0.1 1 -1", "0.3 0.3 0.01", "-0.08", "0.045 -0.22 0")
        out += write_folder(root, name, robot_xml(robot), scene)
    return out


if __name__ == "__main__":
    main(write)
