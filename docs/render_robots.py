"""Render every robot's ``home`` pose (models_xml/<robot>/scene.xml, its "side" camera) to
``docs/img/<robot>.png``: ``MUJOCO_GL=egl python docs/render_robots.py [OUT_DIR]``.

The pictures in the README come from this script; the scene is the shipped Menagerie folder, so
what is drawn is the model the package simulates, at rest under gravity.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def render(scene: Path, width: int = 480, height: int = 360) -> np.ndarray:
    """RGB image (height, width, 3) of ``scene`` at its home keyframe, from camera "side"."""
    m = mujoco.MjModel.from_xml_path(str(scene))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_forward(m, d)
    with mujoco.Renderer(m, height, width) as r:
        r.update_scene(d, camera="side")
        return r.render()


def main(out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    written = []
    for scene in sorted((ROOT / "models_xml").glob("*/scene.xml")):
        path = out / f"{scene.parent.name}.png"
        plt.imsave(path, render(scene))
        written.append(path)
    return written


if __name__ == "__main__":
    for p in main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "docs" / "img"):
        print(p)
