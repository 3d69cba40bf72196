"""Physical effects, one module each, registered by their names in shared/EFFECTS.md."""

from . import (asymmetry, creep, crosstalk, delay, drift, hysteresis, payload,  # noqa: F401
               quantization, stiffening)
from .base import (HOOKS, KIND_REGISTRY, REGISTRY, Effect, Param, effect_class, register,
                   registry_for)

__all__ = ["Effect", "Param", "REGISTRY", "KIND_REGISTRY", "HOOKS", "register", "registry_for",
           "effect_class"]
