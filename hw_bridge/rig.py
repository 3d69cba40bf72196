"""Rig files: which serial ports, limits, sensors and settle rules a hardware backend uses.

A rig file is YAML; its schema is documented in ``hw_bridge/README.md``. :func:`load_rig`
checks every key and value and raises :class:`~softenvs.hw.errors.RigError` with a one-line
message naming the file and the key. Relative paths inside the file (``model``, ``record``)
are resolved against the file's folder. Units: bar, s, mm, as the key names say.
"""

from __future__ import annotations

import math
import numbers
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from softenvs.registration import pneumatic_arms

from .errors import RigError
from .safety import LINK_KEYS, Limits, LimitsError

__all__ = ["Rig", "RegulatorLink", "TrackerConfig", "SettleConfig", "RecordConfig", "EmulateConfig",
           "load_rig", "rig_from_mapping", "ROLES"]

"""Envs whose robot a rig can drive, with their number of segments (tip sensors)."""

ROLES = {1: ("distal_tip",), 2: ("proximal_tip", "distal_tip")}
"""Tip-sensor roles by number of segments, in the order of ``tip_poses`` (as softenvs.replay)."""

_HANDLE_RE = re.compile(r"[0-9A-Fa-f]{2}\Z")

MAX_DURATION_S = 3600.0
"""Upper bound of every duration in a rig file (s): a wait, timeout or period past an hour is a typo."""


@dataclass(frozen=True)
class RegulatorLink:
    """Serial link to the regulator bridge: port path, baud, reply timeout (s), retries, watchdog (s)."""

    port: str
    baudrate: int = 115200
    timeout_s: float = 0.2
    retries: int = 3
    connect_timeout_s: float = 3.0
    watchdog_s: float | None = 1.0


@dataclass(frozen=True)
class TrackerConfig:
    """NDI Aurora link and sensors: ``base`` handle (None: no base sensor, tips in the field
    generator's frame) and ``tips`` {role: handle}.

    ``missing_retries``: frames re-read (one Aurora frame period apart) before a missing sensor
    raises. ``stale_after_s``: a frame counter that does not advance for this long raises.
    """

    port: str
    base: str | None
    tips: dict[str, str]
    baudrate: int = 9600
    timeout_s: float = 1.0
    retries: int = 2
    missing_retries: int = 3
    stale_after_s: float = 0.5


@dataclass(frozen=True)
class SettleConfig:
    """How the backend waits (s, bar, mm).

    ``hold_s``: default settle of a protocol command (seed 000: 2 s). On ``reset``: vent, wait until
    every measured pressure is at most ``vent_tolerance_bar`` (at most ``vent_timeout_s``), wait
    ``rest_s``, then, unless ``still_tolerance_mm`` is null, read the tips every ``still_interval_s``
    until no tip moved more than ``still_tolerance_mm`` (at most ``still_timeout_s``, then a warning).
    """

    hold_s: float = 2.0
    vent_tolerance_bar: float = 0.02
    vent_timeout_s: float = 5.0
    rest_s: float = 3.0
    still_tolerance_mm: float | None = 0.05
    still_interval_s: float = 0.5
    still_timeout_s: float = 30.0


@dataclass(frozen=True)
class RecordConfig:
    """Canonical log to append every sample to; ``sample_period_s`` adds samples during waits."""

    path: Path
    sample_period_s: float | None = None


@dataclass(frozen=True)
class EmulateConfig:
    """Settings of ``softenvs-hw emulate`` (ignored by the backend).

    ``effects``: softenvs effects of the emulated robot (as ``gym.make(effects=...)``); ``noise_m``:
    EM noise std (m); ``seed``; ``tau_s``: regulator lag (s); ``watchdog_ms``: firmware watchdog;
    ``firmware_max_bar``: compiled-in upper limits (default: the rig's); ``base_position_mm`` and
    ``base_quat_wxyz``: fixed pose of the base sensor in the field generator frame;
    ``rms_error_mm``: the error the Aurora reports per pose.
    """

    effects: Any = None
    noise_m: float = 5e-5
    seed: int = 0
    tau_s: float = 0.05
    watchdog_ms: int = 1000
    firmware_max_bar: tuple[float, ...] | None = None
    base_position_mm: tuple[float, float, float] = (-6.0, -49.4, -217.9)
    base_quat_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    rms_error_mm: float = 0.05


@dataclass(frozen=True)
class Rig:
    """A parsed rig file (see hw_bridge/README.md)."""

    name: str
    path: Path | None
    limits: Limits
    regulator: RegulatorLink
    tracker: TrackerConfig
    settle: SettleConfig = field(default_factory=SettleConfig)
    env: str | None = None
    model: Path | None = None
    record: RecordConfig | None = None
    emulate: EmulateConfig = field(default_factory=EmulateConfig)
    doc: dict = field(default_factory=dict)
    """The file's YAML content as read (for ``emulate`` to rewrite it)."""

    @property
    def n_segments(self) -> int:
        """Segments of the robot this rig drives (= tip sensors)."""
        return len(self.tracker.tips)

    @property
    def roles(self) -> tuple[str, ...]:
        return ROLES[self.n_segments]

    def handles(self) -> list[str]:
        """Base handle first (if any), then the tip handles in role order."""
        base = [self.tracker.base] if self.tracker.base is not None else []
        return base + [self.tracker.tips[r] for r in self.roles]


class _Section:
    """Reads one mapping of the rig file, naming ``where`` in every error."""

    def __init__(self, src: str, where: str, value: Any, allowed: set[str], required: set[str] = frozenset()):
        self.src, self.where = src, where
        if not isinstance(value, Mapping):
            self.fail(f"must be a mapping, got {type(value).__name__}")
        self.d = dict(value)
        unknown = sorted(set(self.d) - allowed)
        if unknown:
            self.fail(f"unknown key(s) {unknown}; allowed: {sorted(allowed)}")
        missing = sorted(required - set(self.d))
        if missing:
            self.fail(f"lacks {missing}")

    def fail(self, msg: str, key: str | None = None):
        at = f"{self.where}.{key}" if key else self.where
        raise RigError(f"{self.src}: {at}: {msg}")

    def get(self, key: str, default: Any = None) -> Any:
        return self.d.get(key, default)

    def number(self, key: str, default: float, *, positive: bool = True, minimum: float | None = None,
               maximum: float | None = None) -> float:
        """A finite number; ``positive`` (> 0) or >= ``minimum``; <= ``maximum``, which for a
        duration (a key ending in ``_s``) defaults to MAX_DURATION_S so no wait is unbounded."""
        v = self.d.get(key, default)
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(float(v)):
            self.fail(f"must be a finite number, got {v!r}", key)
        v = float(v)
        if positive and v <= 0:
            self.fail(f"must be positive, got {v:g}", key)
        if minimum is not None and v < minimum:
            self.fail(f"must be at least {minimum:g}, got {v:g}", key)
        if maximum is None and key.endswith("_s"):
            maximum = MAX_DURATION_S
        if maximum is not None and v > maximum:
            self.fail(f"must be at most {maximum:g}, got {v:g}", key)
        return v

    def integer(self, key: str, default: int, minimum: int = 0) -> int:
        v = self.d.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
            self.fail(f"must be an integer >= {minimum}, got {v!r}", key)
        return int(v)

    def text(self, key: str, default: str | None = None) -> str:
        v = self.d.get(key, default)
        if not isinstance(v, str) or not v.strip():
            self.fail(f"must be a non-empty string, got {v!r}", key)
        return v

    def handle(self, key: str, value: Any = None) -> str:
        v = self.d.get(key) if value is None else value
        if isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= 99:
            v = f"{v:02d}"  # YAML reads an unquoted 10 (or 07) as an int; 0A stays a string
        if not isinstance(v, str) or not _HANDLE_RE.match(v):
            self.fail(f"must be an Aurora port handle of two hex digits (e.g. 0A), got {v!r}", key)
        return v.upper()

    def vector(self, key: str, n: int, default: tuple) -> tuple[float, ...]:
        v = self.d.get(key, default)
        if (not isinstance(v, (list, tuple)) or len(v) != n
                or any(isinstance(x, bool) or not isinstance(x, numbers.Real) or not math.isfinite(x) for x in v)):
            self.fail(f"must be a list of {n} finite numbers, got {v!r}", key)
        return tuple(float(x) for x in v)


def _int_list(sec: _Section, key: str, n: int, lo: int, hi: int, default=None) -> tuple[int, ...]:
    """``sec[key]``: a list of ``n`` different integers in lo..hi (RigError naming the key otherwise)."""
    v = sec.get(key, default)
    if (not isinstance(v, (list, tuple)) or len(v) != n
            or any(isinstance(x, bool) or not isinstance(x, int) or not lo <= x <= hi for x in v) or len(set(v)) != n):
        sec.fail(f"must be a list of {n} different integers in {lo}..{hi}, got {v!r}", key)
    return tuple(int(x) for x in v)


def _path(base: Path | None, value: str) -> Path:
    p = Path(value).expanduser()
    return p if p.is_absolute() or base is None else (base / p)


def rig_from_mapping(doc: Any, path: str | Path | None = None) -> Rig:
    """A :class:`Rig` from a parsed YAML mapping; ``path`` names the file in errors and anchors relative paths."""
    src = str(path) if path is not None else "<rig>"
    base_dir = Path(path).resolve().parent if path is not None else None
    top = _Section(src, "rig", doc, {"name", "env", "model", "regulator", "tracker", "settle", "record", "emulate"},
                   {"regulator", "tracker"})
    name = top.text("name", Path(path).stem if path is not None else "rig")

    env = top.get("env")
    arms = pneumatic_arms()  # {env id: tracked tips}: the arms this rig drives
    if env is not None and env not in arms:
        top.fail(f"must be one of {sorted(arms)}, got {env!r}", "env")
    model = top.get("model")
    if model is not None:
        model = _path(base_dir, top.text("model"))

    reg = _Section(src, "regulator", top.get("regulator"), {"channels", "min_bar", "max_bar", "max_rate_bar_s"} | LINK_KEYS,
                   {"port", "channels", "min_bar", "max_bar"})
    try:
        limits = Limits.from_mapping(reg.d, name=name)
    except LimitsError as exc:
        reg.fail(str(exc))
    watchdog = reg.get("watchdog_s", 1.0)
    link = RegulatorLink(
        port=reg.text("port"),
        baudrate=reg.integer("baudrate", 115200, minimum=1),
        timeout_s=reg.number("timeout_s", 0.2),
        retries=reg.integer("retries", 3),
        connect_timeout_s=reg.number("connect_timeout_s", 3.0),
        watchdog_s=None if watchdog is None else reg.number("watchdog_s", 1.0),
    )

    trk = _Section(src, "tracker", top.get("tracker"),
                   {"port", "baudrate", "timeout_s", "retries", "base", "tips", "missing_retries", "stale_after_s"},
                   {"port", "base", "tips"})
    tips_sec = _Section(src, "tracker.tips", trk.get("tips"), set(ROLES[2]))
    tips = {role: tips_sec.handle(role) for role in tips_sec.d}
    n_seg = len(tips)
    if n_seg not in ROLES or tuple(r for r in ROLES[n_seg] if r in tips) != ROLES[n_seg]:
        tips_sec.fail(f"needs the roles {list(ROLES[1])} (one segment) or {list(ROLES[2])} (two), got {sorted(tips)}")
    base_handle = None if trk.get("base") is None else trk.handle("base")
    handles = [h for h in (base_handle, *tips.values()) if h is not None]
    if len(set(handles)) != len(handles):
        trk.fail(f"base and tips must be different sensors, got base {base_handle} and tips {tips}")
    tracker = TrackerConfig(
        port=trk.text("port"), base=base_handle, tips={r: tips[r] for r in ROLES[n_seg]},
        baudrate=trk.integer("baudrate", 9600, minimum=1), timeout_s=trk.number("timeout_s", 1.0),
        retries=trk.integer("retries", 2), missing_retries=trk.integer("missing_retries", 3),
        stale_after_s=trk.number("stale_after_s", 0.5),
    )
    if env is not None and arms[env] != n_seg:
        top.fail(f"{env} has {arms[env]} tip sensor(s) but tracker.tips names {n_seg}", "env")
    if limits.n_channels != 3 * n_seg:
        reg.fail(f"{limits.n_channels} channels, but {n_seg} segment(s) of tracker.tips need {3 * n_seg}", "channels")

    settle = SettleConfig()
    if top.get("settle") is not None:
        st = _Section(src, "settle", top.get("settle"), set(SettleConfig.__dataclass_fields__))
        still = st.get("still_tolerance_mm", 0.05)
        settle = SettleConfig(
            hold_s=st.number("hold_s", 2.0), vent_tolerance_bar=st.number("vent_tolerance_bar", 0.02),
            vent_timeout_s=st.number("vent_timeout_s", 5.0), rest_s=st.number("rest_s", 3.0, positive=False, minimum=0.0),
            still_tolerance_mm=None if still is None else st.number("still_tolerance_mm", 0.05),
            still_interval_s=st.number("still_interval_s", 0.5), still_timeout_s=st.number("still_timeout_s", 30.0),
        )

    record = None
    rec = top.get("record")
    if isinstance(rec, str):
        record = RecordConfig(_path(base_dir, rec))
    elif rec is not None:
        rs = _Section(src, "record", rec, {"path", "sample_period_s"}, {"path"})
        period = rs.get("sample_period_s")
        record = RecordConfig(_path(base_dir, rs.text("path")),
                              None if period is None else rs.number("sample_period_s", 0.5))

    emulate = EmulateConfig()
    if top.get("emulate") is not None:
        em = _Section(src, "emulate", top.get("emulate"), set(EmulateConfig.__dataclass_fields__))
        fw = em.get("firmware_max_bar")
        if fw is not None:
            if isinstance(fw, numbers.Real) and not isinstance(fw, bool):
                em.d["firmware_max_bar"] = [fw] * limits.n_channels
            fw = em.vector("firmware_max_bar", limits.n_channels, ())
            if any(f < hi for f, hi in zip(fw, limits.max_bar)):
                em.fail(f"{list(fw)} bar is below the rig's max_bar {list(limits.max_bar)}; the bridge "
                        "would refuse such firmware", "firmware_max_bar")
        quat = em.vector("base_quat_wxyz", 4, EmulateConfig.base_quat_wxyz)
        if not 0.5 < math.sqrt(sum(q * q for q in quat)) < 1.5:
            em.fail(f"must be a unit quaternion (w, x, y, z), got {list(quat)}", "base_quat_wxyz")
        emulate = EmulateConfig(
            effects=em.get("effects"), noise_m=em.number("noise_m", 5e-5, positive=False, minimum=0.0),
            seed=em.integer("seed", 0), tau_s=em.number("tau_s", 0.05),
            watchdog_ms=em.integer("watchdog_ms", 1000, minimum=1), firmware_max_bar=fw,
            base_position_mm=em.vector("base_position_mm", 3, EmulateConfig.base_position_mm),
            base_quat_wxyz=quat, rms_error_mm=em.number("rms_error_mm", 0.05, positive=False, minimum=0.0),
        )
    return Rig(name, Path(path) if path is not None else None, limits, link, tracker, settle, env, model, record,
               emulate, dict(doc))


def load_rig(path: str | Path) -> Rig:
    """Read and check a YAML rig file; :class:`RigError` (one line, naming the file) if it cannot be used."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")  # a leading BOM is dropped
    except OSError as exc:
        raise RigError(f"cannot read rig file {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise RigError(f"rig file {path} is not UTF-8 text (byte {exc.object[exc.start]:#04x} at "
                       f"offset {exc.start}); save it as UTF-8") from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise RigError(f"rig file {path} is not valid YAML: {str(exc).splitlines()[0]}") from None
    return rig_from_mapping(doc, path)
