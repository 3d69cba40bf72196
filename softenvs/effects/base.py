"""The effect framework: typed parameters, a registry by EFFECTS.md name, and a fixed set of hooks.

An effect implements only the hooks it needs (dm_control-style; the simulator skips the rest):

``edit_model(opts, robot)``          build time: change the MJCF (tendons, gears, masses).
``on_command(u, t) -> u``            memoryless map of the commanded pressures (regulator side).
``delay_s()``                        transport delay (s) between command and chamber.
``on_apply(u) -> u``                 rate-independent map with state, called when the pressure
                                     reaching the chambers changes (hysteresis).
``advance(u, dt)`` / ``output(u)``   linear time-invariant state evolving with time (creep).
``update_model(model, p, t, base)``  per-solve MjModel edits from the chamber pressure p (bar) and
                                     the time since reset t (s); ``base`` holds the nominal fields.
``reset(rng)`` / ``state()``         internal state and its report for ``info``.

Parameters are declared with a unit, bounds and a default; values are numpy arrays of the declared
shape. ``fit_default`` is the value a fit starts from (often "effect absent").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

#: effects by robot kind, then by EFFECTS.md name: each robot folder registers its own
#: implementations (a DTPM's ``payload`` is not the pneumatic arm's)
KIND_REGISTRY: dict[str, dict[str, type["Effect"]]] = {}
#: the flagship's (kind "pneumatic") effects, the registry most code uses
REGISTRY: dict[str, type["Effect"]] = KIND_REGISTRY.setdefault("pneumatic", {})

HOOKS = ("edit_model", "on_command", "delay_s", "on_apply", "advance", "output", "update_model")


@dataclass(frozen=True)
class Param:
    """A typed effect parameter. unit: SI unit or the log unit stated (bar, deg); shape: () or (n,)."""

    name: str
    unit: str
    default: Any
    lo: float
    hi: float
    doc: str
    fit_start: Any = None  # starting value for fitting; default when None
    fit: bool = True  # False: configuration, not fitted (e.g. a bit depth)
    #: a threshold (e.g. a stick/slip friction): the model switches where a replayed quantity
    #: crosses it, so a log's cost is piecewise constant in it; a fit searches it between the
    #: values the effect reports (``Effect.switch_values``) instead of taking gradient steps
    switch: bool = False

    def array(self, value, shape=None) -> np.ndarray:
        try:
            a = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"parameter {self.name!r}={value!r} is not a number; allowed "
                             f"[{self.lo}, {self.hi}] {self.unit}") from None
        want = np.shape(self.default) if shape is None else shape
        if a.shape != want:
            n = int(np.prod(want)) if want else 1
            if want and a.size and n % a.size == 0:
                a = np.resize(a, want)  # a per-segment default repeated for every segment
            else:
                raise ValueError(f"parameter {self.name!r}: expected shape {want}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"parameter {self.name!r} must be finite, got {value!r}")
        if np.any(a < self.lo) or np.any(a > self.hi):
            raise ValueError(f"parameter {self.name!r}={value!r} outside [{self.lo}, {self.hi}] "
                             f"{self.unit}")
        return a


class Effect:
    """Base class. Subclasses set ``name`` (an EFFECTS.md name), ``params`` and a docstring."""

    name: ClassVar[str] = ""
    params: ClassVar[tuple[Param, ...]] = ()
    #: robot kinds (RobotSpec.kind) the effect can be applied to
    robots: ClassVar[tuple[str, ...]] = ("pneumatic",)
    #: nominal parameters (name prefixes) refitted with the effect when a diagnosis tries it;
    #: None: all of them (an effect that trades against geometry, e.g. a tip mass vs. levers)
    refit_nominal: ClassVar[tuple[str, ...] | None] = ("EI_scale", "gain_scale")

    def __init__(self, robot, **values):
        self.robot = robot
        unknown = set(values) - {p.name for p in self.params}
        if unknown:
            raise ValueError(f"effect {self.name!r} has no parameter(s) {sorted(unknown)}; "
                             f"known: {[p.name for p in self.params]}")
        self.values: dict[str, np.ndarray] = {}
        for p in self.params:
            self.values[p.name] = p.array(values.get(p.name, p.default), self.param_shape(p))
        self.reset(np.random.default_rng(0))

    def param_shape(self, p: Param) -> tuple:
        return np.shape(p.default)

    def __getitem__(self, key: str) -> np.ndarray:
        return self.values[key]

    def implements(self, hook: str) -> bool:
        return getattr(type(self), hook) is not getattr(Effect, hook)

    # ---- hooks (defaults do nothing and are skipped by the simulator) ----
    def edit_model(self, opts, robot) -> None:
        pass

    def on_command(self, u: np.ndarray, t: float) -> np.ndarray:
        return u

    def delay_s(self) -> float:
        return 0.0

    def on_apply(self, u: np.ndarray) -> np.ndarray:
        return u

    def advance(self, u: np.ndarray, dt: float) -> None:
        pass

    def output(self, u: np.ndarray) -> np.ndarray:
        return u

    def update_model(self, model, p: np.ndarray, t: float, base: dict) -> None:
        pass

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def state(self) -> dict:
        return {}

    def switch_values(self) -> dict[str, np.ndarray]:
        """{switch parameter: the values (its unit) it was compared with since reset}: the only
        places a replay's outcome can change as the parameter moves."""
        return {}

    def to_dict(self) -> dict:
        return {k: (v.tolist() if v.ndim else float(v)) for k, v in self.values.items()}


def register(cls: type[Effect]) -> type[Effect]:
    if not cls.name:
        raise TypeError(f"{cls.__name__} needs a name")
    for kind in cls.robots:
        KIND_REGISTRY.setdefault(kind, {})[cls.name] = cls
    return cls


def registry_for(kind: str) -> dict[str, type[Effect]]:
    """The effects a robot kind supports, by name (empty if none registered)."""
    return KIND_REGISTRY.get(kind, {})


def effect_class(name: str, kind: str = "pneumatic") -> type[Effect]:
    reg = registry_for(kind)
    try:
        return reg[name]
    except KeyError:
        raise ValueError(f"unknown effect {name!r} for robot kind {kind!r}; known effects: "
                         f"{sorted(reg)}") from None


__all__ = ["Param", "Effect", "REGISTRY", "KIND_REGISTRY", "register", "registry_for",
           "effect_class", "HOOKS"]
