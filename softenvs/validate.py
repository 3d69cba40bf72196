"""Validation at the boundary: every number that comes from a file or a constructor, checked once.

The schemas live next to what they describe: a robot spec's field declares its unit and allowed
range in its dataclass metadata (``length: float = num(0.022, "m", 0, 1, lo_open=True)``) and
:func:`check_spec` walks the spec; the envs' constructor arguments go through
:func:`check_env_args`; model files (softenvs.modelfile), sidecars (softenvs.logs) and rig files
(softenvs.hw.rig) call :func:`check_number` on what they read. Nothing here runs in ``env.step``.

No pydantic: the specs are frozen dataclasses used everywhere (replace, asdict, fits), so a
pydantic model would duplicate each of them; the checks needed are few (type, finiteness, range,
integer); and every violation must be one line naming the file or argument, the field, the value
and the allowed range, which pydantic's multi-line ValidationError would have to be rewrapped
into anyway. This module imports only the standard library.

Every violation raises ``ValueError`` with one line, e.g.
``model.yaml: robot.segments[0].EI=-1.0 outside (0, 1] N m^2``.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from typing import Any

INF = math.inf

#: bounds of the envs' constructor arguments that keep the simulators bounded in time and memory
#: (measured on a 2-core machine: n_links 100 builds in < 1 s, a 10 s control period of dynamic
#: stepping takes < 6 s per step on every robot)
SETTLE_TIME_S = (0.0, 3600.0)
CONTROL_PERIOD_S = (0.0, 10.0)
N_LINKS_MAX = 100


def num(default, unit: str = "", lo: float = -INF, hi: float = INF, *, integer: bool = False,
        lo_open: bool = False, hi_open: bool = False):
    """A dataclass field with ``default`` whose metadata holds its unit and allowed range."""
    md = {"unit": unit, "range": (lo, hi), "integer": integer, "lo_open": lo_open,
          "hi_open": hi_open}
    if isinstance(default, (list, dict, set)):
        raise TypeError("num() takes an immutable default")
    return dataclasses.field(default=default, metadata=md)


def range_text(lo: float, hi: float, lo_open: bool = False, hi_open: bool = False,
               integer: bool = False) -> str:
    """The allowed range as text: ``(0, 1]``, ``integers in [1, 100]``."""
    def fmt(x):
        return "inf" if x == INF else "-inf" if x == -INF else f"{x:g}"

    s = f"{'(' if lo_open or lo == -INF else '['}{fmt(lo)}, {fmt(hi)}{')' if hi_open or hi == INF else ']'}"
    return f"integers in {s}" if integer else s


def _is_number(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


def check_number(where: str, name: str, value: Any, lo: float = -INF, hi: float = INF,
                 unit: str = "", *, integer: bool = False, lo_open: bool = False,
                 hi_open: bool = False):
    """``value`` as a float (an int if ``integer``), or a one-line ValueError naming ``where``
    (the file or the env), the field, the value and the allowed range (unit)."""
    allowed = range_text(lo, hi, lo_open, hi_open, integer) + (f" {unit}" if unit else "")
    if not _is_number(value):
        raise ValueError(f"{where}: {name}={value!r} is not a number; allowed {allowed}")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{where}: {name}={value!r} is not finite; allowed {allowed}")
    if integer and x != int(x):
        raise ValueError(f"{where}: {name}={value!r} is not an integer; allowed {allowed}")
    if x < lo or x > hi or (lo_open and x == lo) or (hi_open and x == hi):
        raise ValueError(f"{where}: {name}={value!r} outside {allowed}")
    return int(x) if integer else x


def check_vector(where: str, name: str, value: Any, n: int | None, lo: float = -INF,
                 hi: float = INF, unit: str = "", **kw) -> list[float]:
    """A list of ``n`` numbers (any length if None), each checked as :func:`check_number`."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") \
            or not hasattr(value, "__iter__"):
        raise ValueError(f"{where}: {name}={value!r} must be a list of "
                         f"{n if n is not None else ''} numbers".replace("of  ", "of "))
    vals = list(value)
    if n is not None and len(vals) != n:
        raise ValueError(f"{where}: {name} must have {n} values, got {len(vals)}: {value!r}")
    return [check_number(where, f"{name}[{i}]", v, lo, hi, unit, **kw)
            for i, v in enumerate(vals)]


def field_range(f: dataclasses.Field) -> dict | None:
    """The range metadata of a dataclass field (``num``), or None."""
    md = f.metadata
    if "range" not in md:
        return None
    lo, hi = md["range"]
    return {"lo": lo, "hi": hi, "unit": md.get("unit", ""), "integer": md.get("integer", False),
            "lo_open": md.get("lo_open", False), "hi_open": md.get("hi_open", False)}


def check_spec(spec, where: str, prefix: str = "") -> None:
    """Check every field of a (nested) spec dataclass against its ``num`` metadata; a number
    field without metadata must at least be finite. One-line ValueError otherwise."""
    for f in dataclasses.fields(spec):
        v = getattr(spec, f.name)
        name = f"{prefix}{f.name}"
        r = field_range(f)
        if dataclasses.is_dataclass(v) and not isinstance(v, type):
            check_spec(v, where, f"{name}.")
        elif isinstance(v, (tuple, list)) and v and all(dataclasses.is_dataclass(x) for x in v):
            for i, x in enumerate(v):
                check_spec(x, where, f"{name}[{i}].")
        elif r is not None:
            if isinstance(v, (tuple, list)):
                check_vector(where, name, v, None, r["lo"], r["hi"], r["unit"],
                             integer=r["integer"], lo_open=r["lo_open"], hi_open=r["hi_open"])
            elif v is not None:
                check_number(where, name, v, r["lo"], r["hi"], r["unit"], integer=r["integer"],
                             lo_open=r["lo_open"], hi_open=r["hi_open"])
        elif _is_number(v):
            check_number(where, name, v)


def spec_from_mapping(cls, d: Any, where: str, prefix: str = "", nested: dict | None = None):
    """``cls(**d)`` for a spec dataclass read from a file: ``d`` must be a mapping of known
    fields (``nested``: {field: (dataclass, is_tuple)} built recursively), each value then
    checked (:func:`check_spec`). One-line ValueError naming ``where`` and the field otherwise."""
    label = prefix.rstrip(".") or cls.__name__
    if not isinstance(d, dict):
        raise ValueError(f"{where}: {label} must be a mapping, got {type(d).__name__}")
    known = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(str(k) for k in set(d) - set(known))
    if unknown:
        raise ValueError(f"{where}: {label}: unknown field(s) {unknown}; known: {sorted(known)}")
    kw = {}
    for k, v in d.items():
        sub = (nested or {}).get(k)
        if sub is not None:
            sub_cls, many = sub
            if many:
                if not isinstance(v, (list, tuple)) or not v:
                    raise ValueError(f"{where}: {prefix}{k} must be a non-empty list of mappings")
                v = tuple(spec_from_mapping(sub_cls, x, where, f"{prefix}{k}[{i}].")
                          for i, x in enumerate(v))
            else:
                v = spec_from_mapping(sub_cls, v, where, f"{prefix}{k}.")
        else:
            r = field_range(known[k])
            if r is not None and not isinstance(v, (list, tuple)):
                v = check_number(where, f"{prefix}{k}", v, r["lo"], r["hi"], r["unit"],
                                 integer=r["integer"], lo_open=r["lo_open"], hi_open=r["hi_open"])
            elif r is not None:
                v = tuple(check_vector(where, f"{prefix}{k}", v, None, r["lo"], r["hi"],
                                       r["unit"], integer=r["integer"], lo_open=r["lo_open"],
                                       hi_open=r["hi_open"]))
        kw[k] = v
    try:
        obj = cls(**kw)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{where}: {label}: {str(e).splitlines()[0]}") from None
    check_spec(obj, where, prefix)
    return obj


def check_env_args(env: str, *, settle_time=None, control_period=None, n_links=None,
                   n_links_min: int = 1, noise=None, success_tolerance=None,
                   success_unit: str = "m", robot=None, robot_type=None) -> dict:
    """Check an env's constructor arguments (those given, not None); returns them converted
    (floats, int n_links). One-line ValueError naming the env, argument, value and range."""
    out = {}
    if settle_time is not None:
        out["settle_time"] = check_number(env, "settle_time", settle_time, *SETTLE_TIME_S, "s",
                                          lo_open=True)
    if control_period is not None:
        out["control_period"] = check_number(env, "control_period", control_period,
                                             *CONTROL_PERIOD_S, "s", lo_open=True)
    if n_links is not None:
        out["n_links"] = check_number(env, "n_links", n_links, n_links_min, N_LINKS_MAX,
                                      integer=True)
    if noise is not None:
        if not isinstance(noise, bool) and not (isinstance(noise, numbers.Integral)
                                                and noise in (0, 1)):
            raise ValueError(f"{env}: noise={noise!r} must be True or False")
        out["noise"] = bool(noise)
    if success_tolerance is not None:
        out["success_tolerance"] = check_number(env, "success_tolerance", success_tolerance, 0,
                                                INF, success_unit, lo_open=True)
    if robot is not None:
        if robot_type is not None and not isinstance(robot, robot_type):
            raise ValueError(f"{env}: robot must be a {robot_type.__module__}."
                             f"{robot_type.__name__}, got {type(robot).__name__}")
        if dataclasses.is_dataclass(robot):
            check_spec(robot, env, "robot.")
    return out


__all__ = ["num", "check_number", "check_vector", "check_spec", "spec_from_mapping",
           "check_env_args", "range_text", "field_range", "INF", "SETTLE_TIME_S",
           "CONTROL_PERIOD_S", "N_LINKS_MAX"]
