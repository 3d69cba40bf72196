"""Menagerie-style model folders: ``models_xml/<name>/{robot.xml, scene.xml}`` written from a spec.

Every robot's ``export.py`` calls :func:`write_folder` with its robot XML and :func:`scene_xml`,
so the committed files are exactly what the package builds (a test compares them).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Callable

ROOT = Path(__file__).resolve().parents[2] / "models_xml"


def scene_xml(name: str, light: str, floor_size: str, floor_z: str, camera: str,
              note: str = "") -> str:
    """A scene that only includes robot.xml and adds a light, a contact-free floor and the
    "side" camera the envs render with (positions in m, as MJCF strings)."""
    pos, direction = light.split("|")
    extra = f"  <!-- {note} -->\n" if note else ""
    return (f'<mujoco model="{name} scene">\n'
            "  <!-- Only includes the robot and adds a light, a floor (no contacts) and a side "
            "camera. -->\n"
            f"{extra}"
            '  <include file="robot.xml"/>\n'
            "  <worldbody>\n"
            f'    <light name="key" pos="{pos}" dir="{direction}"/>\n'
            f'    <geom name="floor" type="plane" size="{floor_size}" pos="0 0 {floor_z}" '
            'rgba="0.85 0.85 0.85 1"\n'
            '          contype="0" conaffinity="0"/>\n'
            f'    <camera name="side" pos="{camera}" xyaxes="1 0 0 0 0 1"/>\n'
            "  </worldbody>\n"
            "</mujoco>\n")


def write_folder(root: Path, name: str, robot_xml: str, scene: str) -> list[Path]:
    d = Path(root) / name
    d.mkdir(parents=True, exist_ok=True)
    (d / "robot.xml").write_text(robot_xml)
    (d / "scene.xml").write_text(scene)
    return [d / "robot.xml", d / "scene.xml"]


def main(write: Callable[[Path], list[Path]]) -> None:
    """``python -m softenvs.robots.<robot>.export [ROOT]``: print the files written."""
    for p in write(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT):
        print(p)


def new_spec(name: str, timestep: float):
    """An empty MjSpec as every softenvs robot starts: radians, implicit-fast integration at
    ``timestep`` (s), contacts off (the soft bodies do not touch anything), and a "visual"
    default class for massless, collision-free geometry. Returns (spec, visual default)."""
    import mujoco

    spec = mujoco.MjSpec()
    spec.modelname = name
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.compiler.degree = False
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    vis = spec.add_default("visual", spec.default)
    vis.geom.contype = 0
    vis.geom.conaffinity = 0
    vis.geom.group = 1
    vis.geom.density = 0
    vis.geom.mass = 0
    return spec, vis


def add_home(spec, ctrl=None, settle_s: float = 3.0):
    """Add the Menagerie ``home`` keyframe to ``spec``: the pose the robot rests in under gravity
    at the neutral command ``ctrl`` (actuator units; default zeros clipped to each ctrlrange).

    A model without equality constraints is solved as a static equilibrium of its own forces
    (:class:`~softenvs.sim.statics.StaticSolver`: springs, actuators, gravity balance); one with
    closed loops (the DTPM's scissors) is time-stepped for ``settle_s`` seconds from ``qpos0``.
    Returns the spec (the key is part of what ``to_xml`` writes)."""
    import mujoco
    import numpy as np

    from ..sim.statics import StaticSolver

    m = spec.compile()
    d = mujoco.MjData(m)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    limited = m.actuator_ctrllimited.astype(bool)
    c = np.zeros(m.nu) if ctrl is None else np.asarray(ctrl, float)
    d.ctrl[:] = np.where(limited, np.clip(c, lo, hi), c)
    if m.neq == 0 and m.nq == m.nv:
        qpos = StaticSolver(m, d).solve(m.qpos0.copy())
    else:
        for _ in range(int(round(settle_s / m.opt.timestep))):
            mujoco.mj_step(m, d)
        qpos = d.qpos.copy()
    spec.add_key(name="home", qpos=np.round(qpos, 12), ctrl=d.ctrl.copy())
    return spec
