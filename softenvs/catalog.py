"""What the package offers, for ``softenvs list`` and ``softenvs models export``.

Everything is read from the registered envs and the effect classes (no table here names an env
or an effect): an env's robot and first docstring line, its action space and unit, its
observation size, and every effect its robot supports with each parameter's unit and bounds.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys
from pathlib import Path

import numpy as np

from .registration import ENVS


def _env_class(env_id: str):
    return ENVS[env_id].env_class()


def _first_line(doc: str | None) -> str:
    lines = [x.strip() for x in (doc or "").strip().splitlines()]
    return lines[0] if lines else ""


def env_info(env_id: str) -> dict:
    """One env: id, robot (first docstring line), action bounds and unit, observation size,
    step modes, and the names of the effects it supports (``effects="all"``)."""
    import gymnasium as gym

    env = gym.make(env_id, effects="all")
    try:
        u = env.unwrapped
        a = u.action_space
        robot = _first_line(type(u).__doc__).replace(f", ``{env_id}``", "").rstrip(".")
        return {"id": env_id, "robot": robot or type(u).__name__,
                "action": {"shape": list(a.shape), "low": float(np.min(a.low)),
                           "high": float(np.max(a.high)), "unit": u.action_unit},
                "observation_size": int(np.prod(u.observation_space.shape)),
                "step_modes": ["quasistatic", "dynamic"],
                "max_episode_steps": env.spec.max_episode_steps,
                "effects": [e.name for e in u.sim.effects]}
    finally:
        env.close()


def effect_info(env_id: str) -> list[dict]:
    """The effects ``env_id`` supports, each with its docstring's first line and its
    parameters (unit, default, bounds, meaning)."""
    import gymnasium as gym

    env = gym.make(env_id, effects="all")
    try:
        out = []
        for e in env.unwrapped.sim.effects:
            doc = _first_line(type(e).__doc__ or sys.modules[type(e).__module__].__doc__)
            doc = doc[len(e.name) + 2:] if doc.startswith(f"{e.name}: ") else doc
            out.append({"name": e.name, "doc": doc,
                        "params": [{"name": p.name, "unit": p.unit,
                                    "default": np.asarray(p.default).tolist(), "lo": p.lo,
                                    "hi": p.hi, "doc": p.doc} for p in type(e).params]})
        return out
    finally:
        env.close()


def export_models(root, force: bool = False) -> list[Path]:
    """Write every robot's Menagerie folder (robot.xml with its ``home`` key, scene.xml,
    README.md, LICENSE) under ``root``: the builders' XML plus the shipped README and LICENSE.

    The folders are built in a temporary directory beside ``root`` and moved in only if no file
    they contain exists already (``force``: replace those files)."""
    import shutil
    import tempfile

    root = Path(root)
    if root.exists() and not root.is_dir():
        raise ValueError(f"{root} exists and is not a directory")
    root.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=root, prefix=".export-") as tmp:
        built = _write_models(Path(tmp))
        rel = [p.relative_to(tmp) for p in built]
        clash = [str(root / r) for r in rel if (root / r).exists()]
        if clash and not force:
            raise ValueError(f"{clash[0]} exists ({len(clash)} of the {len(rel)} files do); "
                             "pass --force to replace them")
        for r in rel:
            (root / r).parent.mkdir(parents=True, exist_ok=True)
            shutil.move(str(Path(tmp) / r), str(root / r))
    return [root / r for r in rel]


def _write_models(root: Path) -> list[Path]:
    from . import robots

    shipped = Path(importlib.import_module("softenvs.models_xml").__path__[0])
    out: list[Path] = []
    for m in sorted(pkgutil.iter_modules(robots.__path__), key=lambda m: m.name):
        if not m.ispkg:
            continue
        try:
            export = importlib.import_module(f"softenvs.robots.{m.name}.export")
        except ModuleNotFoundError:
            continue
        for f in export.write(root):
            out.append(f)
    for d in sorted({p.parent for p in out}):
        for extra in ("README.md", "LICENSE"):
            src = shipped / d.name / extra
            if src.is_file():
                (d / extra).write_bytes(src.read_bytes())
                out.append(d / extra)
    return out
