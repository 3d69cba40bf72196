"""Pressure limits of a rig and the one gate every pressure command passes.

Units: pressures in **bar** (gauge), rates in **bar/s**, time in **s**; the wire
carries integer **mbar** (:mod:`softenvs.hw.protocol`).

:func:`clamp_command` accepts any Python object and either raises
:class:`CommandError` or returns a float64 array inside the limits:

===============================================  ===================================
input                                            result
===============================================  ===================================
None, str/bytes, mapping, set, bool values,      ``CommandError`` (wrong type)
complex, non-numeric objects
scalar, wrong length, nested / ragged lists      ``CommandError`` (wrong shape)
NaN, +inf, -inf in any channel                   ``CommandError`` (non-finite)
finite value outside ``[min_bar, max_bar]``      clipped to the limit, ``ClampWarning``
change faster than ``max_rate_bar_s``            clipped to the allowed step, ``ClampWarning``
===============================================  ===================================

Infinities are refused rather than clipped: like NaN they mean the controller
upstream is broken (a division by zero), and holding the last safe pressure
is better than driving a chamber to its maximum.

:func:`to_wire_mbar` turns a clamped command into integer millibar, rounded to
the nearest mbar but never past the limits (the limits themselves are rounded
inwards to whole mbar), so no value outside the limits can ever be encoded.

A rig file is YAML with a ``regulator`` section::

    name: korn2026
    regulator:
      channels: 6
      min_bar: 0.0          # one number, or a list of `channels` numbers
      max_bar: 1.6
      max_rate_bar_s: 8.0   # optional (omit or null: no rate limit)

The same section carries the link settings of the regulator bridge (``port``,
``baudrate``, ``timeout_s``, ``retries``, ``connect_timeout_s``,
``watchdog_s``; see hw_bridge/README.md); :class:`Limits` accepts and ignores them.
"""

from __future__ import annotations

import math
import numbers
from decimal import Decimal
import warnings
from collections.abc import Mapping, Set
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .protocol import MAX_ABS_MBAR, MAX_CHANNELS

__all__ = ["Limits", "LimitsError", "CommandError", "ClampWarning", "clamp_command", "to_wire_mbar", "as_vector"]

_MAX_PLAUSIBLE_BAR = MAX_ABS_MBAR / 1000.0

LINK_KEYS = frozenset({"port", "baudrate", "timeout_s", "retries", "connect_timeout_s", "watchdog_s"})
"""Keys of a rig file's regulator section that configure the link, not the limits."""


class CommandError(ValueError):
    """A pressure command that cannot be made safe (wrong type, wrong length, NaN or inf)."""


class LimitsError(ValueError):
    """A rig file or ``Limits`` whose values are missing, inconsistent or implausible."""


class ClampWarning(UserWarning):
    """A command was clipped to the pressure or rate limits before it was sent."""


def _per_channel(name: str, value: Any, n: int) -> tuple[float, ...]:
    if isinstance(value, bool) or value is None or isinstance(value, (str, bytes)):
        raise LimitsError(f"{name} must be a number or a list of {n} numbers, got {value!r}")
    if isinstance(value, numbers.Real):
        values = [value] * n
    else:
        try:
            values = list(value)
        except TypeError:
            raise LimitsError(f"{name} must be a number or a list of {n} numbers, got {value!r}") from None
    if len(values) != n:
        raise LimitsError(f"{name} has {len(values)} entries, expected {n} (one per channel)")
    out = []
    for v in values:
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(float(v)):
            raise LimitsError(f"{name} entries must be finite numbers, got {v!r}")
        out.append(float(v))
    return tuple(out)


@dataclass(frozen=True)
class Limits:
    """Per-channel pressure limits in bar and an optional per-channel rate limit in bar/s."""

    min_bar: tuple[float, ...]
    max_bar: tuple[float, ...]
    max_rate_bar_s: tuple[float, ...] | None = None
    name: str = ""

    def __post_init__(self) -> None:
        if isinstance(self.min_bar, numbers.Real) or isinstance(self.max_bar, numbers.Real):
            raise LimitsError("min_bar and max_bar must be per-channel sequences; use Limits.uniform for one value")
        n = len(self.min_bar)
        if not 1 <= n <= MAX_CHANNELS:
            raise LimitsError(f"limits need 1..{MAX_CHANNELS} channels, got {n}")
        lo = _per_channel("min_bar", self.min_bar, n)
        hi = _per_channel("max_bar", self.max_bar, n)
        object.__setattr__(self, "min_bar", lo)
        object.__setattr__(self, "max_bar", hi)
        for i, (a, b) in enumerate(zip(lo, hi)):
            if not a < b:
                raise LimitsError(f"channel {i + 1}: min_bar {a} must be below max_bar {b}")
            if max(abs(a), abs(b)) > _MAX_PLAUSIBLE_BAR:
                raise LimitsError(f"channel {i + 1}: limits beyond +-{_MAX_PLAUSIBLE_BAR} bar are not plausible")
        if self.max_rate_bar_s is not None:
            rate = _per_channel("max_rate_bar_s", self.max_rate_bar_s, n)
            if any(r <= 0 for r in rate):
                raise LimitsError(f"max_rate_bar_s must be positive, got {rate}")
            object.__setattr__(self, "max_rate_bar_s", rate)
        lo_m, hi_m = self.min_mbar, self.max_mbar
        for i, (a, b) in enumerate(zip(lo_m, hi_m)):
            if a > b:
                raise LimitsError(f"channel {i + 1}: no whole mbar lies between {lo[i]} and {hi[i]} bar")

    @property
    def n_channels(self) -> int:
        """Number of pressure channels."""
        return len(self.min_bar)

    @property
    def min_mbar(self) -> tuple[int, ...]:
        """Lower limits in whole mbar, rounded up so that ``min_mbar / 1000 >= min_bar``."""
        out = []
        for v in self.min_bar:
            m = round(v * 1000.0)
            if m / 1000.0 < v:
                m += 1
            out.append(int(m))
        return tuple(out)

    @property
    def max_mbar(self) -> tuple[int, ...]:
        """Upper limits in whole mbar, rounded down so that ``max_mbar / 1000 <= max_bar``."""
        out = []
        for v in self.max_bar:
            m = round(v * 1000.0)
            if m / 1000.0 > v:
                m -= 1
            out.append(int(m))
        return tuple(out)

    @classmethod
    def uniform(
        cls, n_channels: int, min_bar: float, max_bar: float, max_rate_bar_s: float | None = None, name: str = ""
    ) -> "Limits":
        """Same limits (bar, bar/s) on every one of ``n_channels`` channels."""
        if isinstance(n_channels, bool) or not isinstance(n_channels, int) or n_channels < 1:
            raise LimitsError(f"n_channels must be a positive integer, got {n_channels!r}")
        rate = None if max_rate_bar_s is None else _per_channel("max_rate_bar_s", max_rate_bar_s, n_channels)
        return cls(
            _per_channel("min_bar", min_bar, n_channels), _per_channel("max_bar", max_bar, n_channels), rate, name
        )

    @classmethod
    def from_mapping(cls, section: Mapping[str, Any], name: str = "") -> "Limits":
        """Limits from a rig file's ``regulator`` mapping (keys: channels, min_bar, max_bar, max_rate_bar_s;
        the link keys of :data:`LINK_KEYS` are ignored here)."""
        if not isinstance(section, Mapping):
            raise LimitsError(f"the regulator section must be a mapping, got {type(section).__name__}")
        allowed = {"channels", "min_bar", "max_bar", "max_rate_bar_s"}
        unknown = sorted(set(section) - allowed - LINK_KEYS)
        if unknown:
            raise LimitsError(f"unknown key(s) {unknown} in the regulator section; allowed: {sorted(allowed | LINK_KEYS)}")
        missing = sorted({"channels", "min_bar", "max_bar"} - set(section))
        if missing:
            raise LimitsError(f"the regulator section lacks {missing}")
        n = section["channels"]
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_CHANNELS:
            raise LimitsError(f"channels must be an integer in 1..{MAX_CHANNELS}, got {n!r}")
        rate = section.get("max_rate_bar_s")
        return cls(
            _per_channel("min_bar", section["min_bar"], n),
            _per_channel("max_bar", section["max_bar"], n),
            None if rate is None else _per_channel("max_rate_bar_s", rate, n),
            name,
        )

    @classmethod
    def from_yaml(cls, path: str | Path) -> "Limits":
        """Limits from the ``regulator`` section of a YAML rig file."""
        import yaml

        path = Path(path)
        try:
            doc = yaml.safe_load(path.read_text(encoding="utf-8-sig"))
        except OSError as exc:
            raise LimitsError(f"cannot read rig file {path}: {exc.strerror or exc}") from None
        except UnicodeDecodeError as exc:
            raise LimitsError(f"rig file {path} is not UTF-8 text (offset {exc.start})") from None
        except yaml.YAMLError as exc:
            raise LimitsError(f"rig file {path} is not valid YAML: {str(exc).splitlines()[0]}") from None
        if not isinstance(doc, Mapping) or "regulator" not in doc:
            raise LimitsError(f"rig file {path} has no 'regulator' section")
        try:
            return cls.from_mapping(doc["regulator"], name=str(doc.get("name", path.stem)))
        except LimitsError as exc:
            raise LimitsError(f"{path}: {exc}") from None


def as_vector(x: Any, n: int, what: str = "command", unit: str = "bar") -> np.ndarray:
    """``x`` as a float64 vector of length ``n`` (non-finite values kept), or CommandError whose message
    names ``unit`` (the check of :func:`clamp_command`, for commands in other units: kPa, us)."""
    try:
        return _as_vector(x, n, what)
    except CommandError as exc:
        if unit == "bar":
            raise
        msg = str(exc).replace("pressures in bar", f"values in {unit}").replace("pressure in bar", f"value in {unit}")
        raise CommandError(msg.replace(" in bar", f" in {unit}")) from None


def _as_vector(x: Any, n: int, what: str = "command") -> np.ndarray:
    """``x`` as a float64 vector of length ``n``, or CommandError; non-finite values are kept."""
    if x is None:
        raise CommandError(f"{what} is None; expected {n} pressures in bar")
    if isinstance(x, (str, bytes, bytearray, memoryview)):
        raise CommandError(f"{what} is a {type(x).__name__}; expected a sequence of {n} numbers in bar")
    if isinstance(x, (Mapping, Set)):
        raise CommandError(f"{what} is a {type(x).__name__}, which has no channel order; expected {n} numbers")
    if isinstance(x, (bool, np.bool_, numbers.Number)):
        raise CommandError(f"{what} is a single {type(x).__name__}; expected a sequence of {n} numbers in bar")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            arr = np.asarray(x)
    except (ValueError, TypeError, OverflowError, RecursionError) as exc:
        raise CommandError(f"{what} is not a flat sequence of numbers ({str(exc).splitlines()[0][:80]})") from None
    if arr.ndim != 1 or arr.shape[0] != n:
        raise CommandError(f"{what} has shape {arr.shape}; expected ({n},), one pressure in bar per channel")
    kind = arr.dtype.kind
    if kind in "iu":
        return arr.astype(np.float64)
    if kind == "f":
        if arr.dtype.itemsize > 8:  # long double: clip finite values first so they stay finite in float64
            arr = np.where(np.isfinite(arr), np.clip(arr, -1e300, 1e300), arr)
        return arr.astype(np.float64)
    if kind == "O":
        out = np.empty(n, dtype=np.float64)
        for i, item in enumerate(arr):
            if isinstance(item, (bool, np.bool_)) or not isinstance(item, (numbers.Real, Decimal)):
                raise CommandError(f"{what} channel {i + 1} is a {type(item).__name__}; expected a real number in bar")
            try:
                out[i] = float(item)
            except (OverflowError, ValueError, TypeError):
                raise CommandError(f"{what} channel {i + 1} ({_short(item)}) cannot be converted to a float") from None
        return out
    names = {"b": "booleans", "c": "complex numbers", "U": "strings", "S": "bytes", "M": "datetimes", "m": "timedeltas"}
    raise CommandError(f"{what} holds {names.get(kind, arr.dtype.name)}; expected real numbers in bar")


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 30 else text[:27] + "..."


def clamp_command(
    x: Any, limits: Limits, *, previous: Any = None, dt_s: float | None = None, stacklevel: int = 2
) -> np.ndarray:
    """Validate ``x`` (bar) and return it clipped into ``limits`` as a new float64 array.

    Raises :class:`CommandError` for anything of the wrong type or length and
    for NaN/inf; clips finite out-of-range values with a :class:`ClampWarning`.
    With ``limits.max_rate_bar_s`` set and ``previous`` (bar) and ``dt_s`` (s,
    time since ``previous`` was sent) given, each channel's change is also
    limited to ``max_rate_bar_s * dt_s``; the first command (``previous=None``)
    is only range-limited. ``stacklevel`` is passed to ``warnings.warn``.
    """
    n = limits.n_channels
    values = _as_vector(x, n)
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        i = int(bad[0])
        raise CommandError(f"command channel {i + 1} is {float(values[i])}; NaN and infinite pressures are refused")
    lo = np.asarray(limits.min_bar)
    hi = np.asarray(limits.max_bar)
    clipped = np.clip(values, lo, hi)
    out_of_range = np.flatnonzero(clipped != values)
    if out_of_range.size:
        parts = ", ".join(f"ch{i + 1} {values[i]:.4g}->{clipped[i]:.4g}" for i in out_of_range[:4])
        more = f" (+{out_of_range.size - 4} more)" if out_of_range.size > 4 else ""
        of = f" of {limits.name}" if limits.name else ""
        warnings.warn(ClampWarning(f"pressure command clipped to the limits{of} (bar): {parts}{more}"), stacklevel=stacklevel)
    if limits.max_rate_bar_s is not None and previous is not None:
        prev = _as_vector(previous, n, what="previous command")
        if not np.all(np.isfinite(prev)):
            raise CommandError("previous command holds NaN or inf; cannot apply the rate limit")
        if dt_s is None or isinstance(dt_s, bool) or not isinstance(dt_s, numbers.Real) or not math.isfinite(dt_s) or dt_s < 0:
            raise CommandError(f"dt_s must be a finite number of seconds >= 0 with a rate limit, got {dt_s!r}")
        step = np.asarray(limits.max_rate_bar_s) * float(dt_s)
        limited = np.clip(clipped, prev - step, prev + step)
        limited = np.clip(limited, lo, hi)
        too_fast = np.flatnonzero(limited != clipped)
        if too_fast.size:
            parts = ", ".join(f"ch{i + 1} {clipped[i]:.4g}->{limited[i]:.4g}" for i in too_fast[:4])
            warnings.warn(ClampWarning(f"pressure command rate-limited over {dt_s:.3g} s in bar: {parts}"), stacklevel=stacklevel)
        clipped = limited
    return clipped


def to_wire_mbar(bar: Sequence[float] | np.ndarray, limits: Limits) -> tuple[int, ...]:
    """A clamped command in bar as integer mbar, guaranteed inside ``limits.min_mbar..max_mbar``."""
    values = _as_vector(bar, limits.n_channels)
    if not np.all(np.isfinite(values)):
        raise CommandError("cannot encode NaN or infinite pressures")
    mbar = np.rint(np.clip(values, -_MAX_PLAUSIBLE_BAR, _MAX_PLAUSIBLE_BAR) * 1000.0).astype(np.int64)
    mbar = np.clip(mbar, limits.min_mbar, limits.max_mbar)
    return tuple(int(v) for v in mbar)
