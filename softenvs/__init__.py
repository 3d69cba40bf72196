"""softenvs: Gymnasium environments of soft robots on MuJoCo 4, with fittable physical effects."""

import os

# headless by default: MuJoCo's Renderer needs a GL platform chosen before mujoco loads one
if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

from .registration import ENVS, register_envs

__version__ = "0.1.0"

register_envs()


def load_plugin(source):
    """Load a plugin effect file (``.py`` path) or module; returns the Effect classes it
    registered (softenvs.plugins)."""
    from .plugins import load_plugin as _load

    return _load(source)


__all__ = ["ENVS", "register_envs", "load_plugin", "__version__"]
