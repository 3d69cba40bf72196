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

An effect also describes itself to the loop, each with a default, so no table elsewhere names it:
``stage`` (its place on the signal path; default from the hooks it implements, ``HOOK_STAGES``),
``signature(view)`` and ``signature_text`` (the residual regressor diagnose builds from a log, and
its sentence; default: none, and diagnose uses the effect's own first-order response, see
softenvs.diagnose.response_signature), ``Param.grid`` (values searched for a non-smooth
parameter), ``refit_nominal`` and ``requires(robot)`` (whether a robot can carry it at all).
What a replay needs to know is read off the hooks where it can be: ``readout_only()`` (no hook of
``HOOKS``: it changes only what the sensors report) and ``stateful()`` (it implements ``reset``);
physical properties that cannot be are class attributes with a default: ``load_param`` (the
parameter that is a load hung on the robot) and ``time_stepped`` (it needs time-stepped physics).

Registries are per robot kind and filled on first use: the packages a kind's registration entry
names (``softenvs.registration.Robot.effect_kind`` / ``effect_package``) have every module imported
(``pkgutil``), then installed plugins (entry-point group ``softenvs.effects``,
softenvs.plugins). A new effect is one module in such a package.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

HOOKS = ("edit_model", "on_command", "delay_s", "on_apply", "advance", "output", "update_model")

#: default place on the signal path of an effect by the first hook it implements (in this
#: order: command side to plant side); an effect may set ``stage`` itself
HOOK_STAGES = {"on_command": 10.0, "delay_s": 20.0, "on_apply": 30.0, "advance": 40.0,
               "output": 40.0, "edit_model": 50.0, "update_model": 60.0}


class _Kinds(dict):
    """kind -> {name: Effect class}; a kind's effect packages are imported the first time it
    is looked up (``_load_kind``). Writes (``register``) go to the plain dicts."""

    def _ensure(self, kind):
        if isinstance(kind, str) and not dict.__contains__(self, kind):
            _load_kind(kind)

    def __getitem__(self, kind):
        self._ensure(kind)
        return dict.__getitem__(self, kind)

    def get(self, kind, default=None):
        self._ensure(kind)
        return dict.get(self, kind, default)

    def __contains__(self, kind):
        self._ensure(kind)
        return dict.__contains__(self, kind)

    def values(self):
        load_all()
        return dict.values(self)

    def items(self):
        load_all()
        return dict.items(self)

    def __iter__(self):
        load_all()
        return dict.__iter__(self)


#: effects by robot kind, then by EFFECTS.md name: each robot folder registers its own
#: implementations (a DTPM's ``payload`` is not the pneumatic arm's)
KIND_REGISTRY: dict[str, dict[str, type["Effect"]]] = _Kinds()
_ENTRY_POINTS_LOADED = [False]
#: entry-point group of installed plugin effects (softenvs.plugins)
ENTRY_POINT_GROUP = "softenvs.effects"


class PluginError(Exception):
    """A plugin that cannot be loaded or whose effect misbehaves; the message is one line naming
    the plugin (file, module or distribution). Not a ValueError: a fit, which takes a
    ValueError of a replay as a bad parameter point, lets it through."""


def _kind_packages() -> dict[str, list[str]]:
    """kind -> effect packages, from the registration entries (softenvs.registration)."""
    from ..registration import ENVS

    out: dict[str, list[str]] = {}
    for entry in ENVS.values():
        kind, pkg = getattr(entry, "effect_kind", None), getattr(entry, "effect_package", None)
        if kind and pkg and pkg not in out.setdefault(kind, []):
            out[kind].append(pkg)
    return out


def _load_kind(kind: str) -> None:
    """Import every module of the kind's effect packages (each registers its effects), then
    the installed plugins (once)."""
    dict.setdefault(KIND_REGISTRY, kind, {})
    for pkg in _kind_packages().get(kind, []):
        mod = importlib.import_module(pkg)
        for info in pkgutil.iter_modules(getattr(mod, "__path__", [])):
            if not info.name.startswith("_") and info.name != "base":
                importlib.import_module(f"{pkg}.{info.name}")
    if not _ENTRY_POINTS_LOADED[0]:
        _ENTRY_POINTS_LOADED[0] = True
        load_entry_points()


def load_entry_points() -> list[str]:
    """Import every installed plugin of the entry-point group ``softenvs.effects`` (each entry
    names a module or a module:attribute whose import registers its effects); the classes it
    registers record ``origin`` = "entry point NAME (distribution DIST)". Returns the origins;
    PluginError (one line) for one that fails to import."""
    from importlib.metadata import entry_points

    out = []
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        dist = getattr(getattr(ep, "dist", None), "name", None) or "?"
        origin = f"entry point {ep.name} = {ep.value} (distribution {dist})"
        before = {k: dict(v) for k, v in dict.items(KIND_REGISTRY)}
        try:
            ep.load()
        except Exception as exc:  # the plugin's own code: any error, reported in one line
            raise PluginError(f"plugin {origin}: cannot be imported: {type(exc).__name__}: "
                              f"{str(exc).splitlines()[0] if str(exc) else ''}") from None
        mark_new(before, origin)
        out.append(origin)
    return out


def mark_new(before: dict, origin: str) -> list[type["Effect"]]:
    """Record ``origin`` on every class registered since the snapshot ``before`` (kind ->
    {name: class}); a plugin that replaces a built-in of the same name is refused."""
    new = []
    for kind, reg in dict.items(KIND_REGISTRY):
        for name, cls in reg.items():
            old = before.get(kind, {}).get(name)
            if old is cls:
                continue
            if old is not None and old.origin is None:
                reg[name] = old
                raise PluginError(f"plugin {origin}: effect {name!r} is already a built-in "
                                  f"effect of robot kind {kind!r}; choose another name")
            if cls.origin is None:
                cls.origin = origin
            new.append(cls)
    return new


def load_all() -> None:
    """Fill the registry of every kind a registration entry names."""
    for kind in _kind_packages():
        if not dict.__contains__(KIND_REGISTRY, kind):
            _load_kind(kind)


class _KindView(Mapping):
    """The registry of one kind as a read-only mapping (loaded on first use)."""

    def __init__(self, kind: str):
        self.kind = kind

    def _reg(self):
        return KIND_REGISTRY[self.kind]

    def __getitem__(self, name):
        return self._reg()[name]

    def __iter__(self):
        return iter(self._reg())

    def __len__(self):
        return len(self._reg())

    def __repr__(self):
        return repr(self._reg())


#: the flagship's (kind "pneumatic") effects, the registry most code uses
REGISTRY: Mapping[str, type["Effect"]] = _KindView("pneumatic")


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
    #: values a fit searches for a non-smooth parameter (e.g. a delay in samples, a regulator
    #: step) before the smooth ones are fitted; None: fitted by least squares (or held)
    grid: tuple[float, ...] | None = None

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
    #: place on the signal path (smaller: nearer the command); None: from the hooks implemented
    #: (``HOOK_STAGES``); effects of one stage run in name order
    stage: ClassVar[float | None] = None
    #: the sentence diagnose prints for the residual this effect leaves when missing
    signature_text: ClassVar[str] = ""
    #: "": the signature's share of residual variance on its own; "own_commands": beyond what a
    #: linear gain on the own commands explains (for effects a nominal gain partly mimics)
    signature_beyond: ClassVar[str] = ""
    #: the parameter that is a load hung on the robot (a payload's mass in kg, PAUL's count of
    #: extra segments): a protocol that changes the load within a log sets it there, per block
    #: (the DTPM's seed-002 schedule, scissor_dtpm.synth / .loop) or per row (PAUL's recorded
    #: load, paul_segment.sim.set_load); None: the effect is not a load
    load_param: ClassVar[str | None] = None
    #: the effect only shows while the robot moves (inertia, a swing after a command step), so a
    #: quasi-static solve cannot carry it: a simulator with both modes time-steps the physics when
    #: an effect sets this (the trunk arm's ``dynamics``, softenvs.robots.trunk_arm.sim)
    time_stepped: ClassVar[bool] = False
    #: where the class came from when a plugin registered it (softenvs.plugins): file path,
    #: module or distribution; None for the package's own effects
    origin: ClassVar[str | None] = None

    def __init__(self, robot, **values):
        self.robot = robot
        unknown = set(values) - {p.name for p in self.params}
        if unknown:
            raise ValueError(f"effect {self.name!r} has no parameter(s) {sorted(unknown)}; "
                             f"known: {[p.name for p in self.params]}")
        self.values: dict[str, np.ndarray] = {}
        for p in self.params:
            self.values[p.name] = p.array(values.get(p.name, p.default), self.param_shape(p))
        if type(self).origin is not None:  # a plugin's: its hooks are checked where called
            _guard_hooks(self)
        self.reset(np.random.default_rng(0))

    def __getstate__(self):
        state = dict(self.__dict__)
        if type(self).origin is not None:  # the hook guards are closures: rebuilt on load
            for hook in HOOKS + ("reset", "state"):
                state.pop(hook, None)
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        if type(self).origin is not None:
            _guard_hooks(self)

    def param_shape(self, p: Param) -> tuple:
        return np.shape(p.default)

    def __getitem__(self, key: str) -> np.ndarray:
        return self.values[key]

    def implements(self, hook: str) -> bool:
        return getattr(type(self), hook) is not getattr(Effect, hook)

    # ---- self-description (class level; defaults for effects that bring none) ----
    @classmethod
    def hooks(cls) -> tuple[str, ...]:
        """The hooks this class implements (of ``HOOKS``)."""
        return tuple(h for h in HOOKS if getattr(cls, h) is not getattr(Effect, h))

    @classmethod
    def stage_of(cls) -> float:
        """Position on the signal path: ``stage`` if set, else the earliest ``HOOK_STAGES`` of
        the hooks implemented (100 for none)."""
        if cls.stage is not None:
            return float(cls.stage)
        return min((HOOK_STAGES[h] for h in cls.hooks() if h in HOOK_STAGES), default=100.0)

    @classmethod
    def readout_only(cls) -> bool:
        """Whether the effect changes only what the sensors report, not the mechanics: it
        implements none of ``HOOKS`` (each acts on the command, its transport or the plant), so
        it acts through its robot's read-out methods alone (the trunk's ``response``, PAUL's
        ``sensor_strain`` / ``sensor_response``). A replay may solve the mechanics without it
        (and cache them across its parameters)."""
        return not cls.hooks()

    @classmethod
    def stateful(cls) -> bool:
        """Whether the effect carries a state from one command to the next: it implements
        ``reset``, where that state starts. A replay then depends on the path of the commands,
        so it restarts the effect wherever the protocol restarts the robot (e.g. the DTPM's load
        blocks, each from the home pose) instead of running a whole log in one simulator."""
        return getattr(cls, "reset") is not getattr(Effect, "reset")

    @classmethod
    def requires(cls, robot) -> bool:
        """Whether ``robot`` can carry this effect at all (e.g. crosstalk needs two segments)."""
        return True

    @classmethod
    def signature(cls, view) -> np.ndarray | None:
        """Regressor (N, k) built from a log alone (``view``: softenvs.diagnose.SignatureView)
        whose share of the residual variance is this effect's residual signature; None: the
        generic one (the effect's own first-order response, softenvs.diagnose)."""
        return None

    @classmethod
    def description(cls) -> str:
        """``signature_text``, else a generic sentence naming the hooks."""
        if cls.signature_text:
            return cls.signature_text
        return (f"residual follows {cls.name}'s own response (through "
                f"{', '.join(cls.hooks()) or 'no hook'})")

    @classmethod
    def grids(cls) -> dict[str, tuple[float, ...]]:
        """{parameter: grid} of the parameters searched on a grid (``Param.grid``)."""
        return {p.name: tuple(p.grid) for p in cls.params if p.grid is not None}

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


def _plugin_error(eff: Effect, hook: str, what: str) -> "PluginError":
    return PluginError(f"plugin effect {eff.name!r} ({type(eff).origin}): {hook} {what}")


def _guard_hooks(eff: Effect) -> None:
    """Wrap the hooks a plugin effect implements (instance attributes; the package's own effects
    are never wrapped): an exception, a non-finite value or an array of another shape than its
    input becomes a one-line PluginError naming the effect, its plugin and the hook."""
    import functools

    def call(hook, fn, *args):
        try:
            return fn(*args)
        except PluginError:
            raise
        except Exception as exc:  # the plugin's code: any error, in one line
            msg = str(exc).splitlines()[0] if str(exc) else ""
            raise _plugin_error(eff, hook, f"raised {type(exc).__name__}: {msg}") from None

    def same_shape(hook, fn):
        @functools.wraps(fn)
        def wrapped(u, *rest):
            out = call(hook, fn, u, *rest)
            try:
                a = np.asarray(out, dtype=float)
            except (TypeError, ValueError):
                raise _plugin_error(eff, hook, f"returned {type(out).__name__}, not an array "
                                               "of numbers") from None
            if a.shape != np.shape(u):
                raise _plugin_error(eff, hook, f"returned shape {a.shape}, expected "
                                               f"{np.shape(u)} (the shape of its input)")
            if not np.all(np.isfinite(a)):
                raise _plugin_error(eff, hook, "returned NaN or infinite values")
            return a
        return wrapped

    def plain(hook, fn):
        @functools.wraps(fn)
        def wrapped(*args):
            return call(hook, fn, *args)
        return wrapped

    def delay(fn):
        @functools.wraps(fn)
        def wrapped():
            out = call("delay_s", fn)
            try:
                d = float(out)
            except (TypeError, ValueError):
                raise _plugin_error(eff, "delay_s", f"returned {out!r}, not seconds") from None
            if not np.isfinite(d) or d < 0:
                raise _plugin_error(eff, "delay_s", f"returned {d!r} s (must be finite, >= 0)")
            return d
        return wrapped

    def plant(fn):
        @functools.wraps(fn)
        def wrapped(model, *rest):
            call("update_model", fn, model, *rest)
            if not np.all(np.isfinite(model.jnt_stiffness)):
                raise _plugin_error(eff, "update_model", "left NaN or infinite joint stiffness")
        return wrapped

    for hook in type(eff).hooks():
        fn = getattr(eff, hook)
        if hook in ("on_command", "on_apply", "output"):
            setattr(eff, hook, same_shape(hook, fn))
        elif hook == "delay_s":
            setattr(eff, hook, delay(fn))
        elif hook == "update_model":
            setattr(eff, hook, plant(fn))
        else:
            setattr(eff, hook, plain(hook, fn))
    for hook in ("reset", "state"):
        if getattr(type(eff), hook) is not getattr(Effect, hook):
            setattr(eff, hook, plain(hook, getattr(eff, hook)))


def register(cls: type[Effect]) -> type[Effect]:
    """Class decorator: add ``cls`` to the registry of each kind in ``cls.robots``."""
    if not cls.name:
        raise TypeError(f"{cls.__name__} needs a name")
    for kind in cls.robots:
        if kind not in KIND_REGISTRY:  # loads the kind's own effects first
            dict.__setitem__(KIND_REGISTRY, kind, {})
        KIND_REGISTRY[kind][cls.name] = cls
    return cls


def registry_for(kind: str) -> dict[str, type[Effect]]:
    """The effects a robot kind supports, by name (empty if none registered)."""
    return KIND_REGISTRY.get(kind, {})


def sort_by_stage(effects: list) -> list:
    """Effect instances in signal-path order (``Effect.stage_of``, then name)."""
    return sorted(effects, key=lambda e: (type(e).stage_of(), e.name))


def effect_class(name: str, kind: str = "pneumatic") -> type[Effect]:
    reg = registry_for(kind)
    try:
        return reg[name]
    except KeyError:
        raise ValueError(f"unknown effect {name!r} for robot kind {kind!r}; known effects: "
                         f"{sorted(reg)}") from None


__all__ = ["Param", "Effect", "REGISTRY", "KIND_REGISTRY", "register", "registry_for",
           "effect_class", "HOOKS", "HOOK_STAGES", "sort_by_stage", "PluginError", "ENTRY_POINT_GROUP",
           "load_entry_points", "load_all", "mark_new"]
