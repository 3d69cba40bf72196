"""Physical effects of the flagship (robot kind "pneumatic"), one module each, registered by their
names in shared/EFFECTS.md. Nothing here imports them: the first lookup of the kind's registry
imports every module of this package (softenvs.effects.base), so a new effect is a new module."""

from .base import (HOOKS, KIND_REGISTRY, REGISTRY, Effect, Param, PluginError, effect_class,
                   register, registry_for)

__all__ = ["Effect", "Param", "REGISTRY", "KIND_REGISTRY", "HOOKS", "register", "registry_for",
           "effect_class", "PluginError"]
