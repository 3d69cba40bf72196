"""Physical effects, one module each, registered by their names in shared/EFFECTS.md."""

from . import (asymmetry, creep, crosstalk, delay, drift, hysteresis, payload,  # noqa: F401
               quantization, stiffening)
from .base import HOOKS, REGISTRY, Effect, Param, effect_class, register

__all__ = ["Effect", "Param", "REGISTRY", "HOOKS", "register", "effect_class"]
