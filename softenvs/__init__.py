"""softenvs: Gymnasium environments of soft robots on MuJoCo 4, with fittable physical effects."""

import os

# headless by default: MuJoCo's Renderer needs a GL platform chosen before mujoco loads one
if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

from .registration import ENVS, register_envs

__version__ = "0.1.0"

register_envs()

__all__ = ["ENVS", "register_envs", "__version__"]
