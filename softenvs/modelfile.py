"""Fitted model files (YAML): what ``calibrate`` writes and ``gym.make(ID, model=FILE)`` loads.

Format ``softenvs-model/1``::

    format: softenvs-model/1
    env: SoftPneumatic2Seg-v0
    robot: {base_length: 0.035, ..., segments: [{EI: 0.00027, chamber_area: 8e-06, ...}, ...]}
    measurement: {translation_m: [x, y, z], rotvec_rad: [rx, ry, rz], noise_m: 5e-05}
    effects: {creep: {fraction: 0.35, tau_s: 0.5, ...}, delay: {delay_s: 0.5}}
    provenance: {log: ..., created: ..., heldout_rmse_mm: ..., softenvs: 0.1.0}

Every quantity is SI (m, kg, N m^2, rad, s) except where an effect's parameter states bar or deg.

Robots of the channel loop (softenvs.loop: PaulSegment-v0, TrunkArm-v0, ScissorDTPM-v0) write the
same format with ``nominal`` in place of ``robot`` and ``measurement``: the values of the robot
adapter's nominal parameters (``LoopAdapter.nominal``: scale factors on the robot's spec or
offsets, each with its unit there), which the env applies to its nominal spec::

    format: softenvs-model/1
    env: PaulSegment-v0
    nominal: {EI_scale: 1.08, EA_scale: 0.97, ...}
    effects: {crosstalk: {gain: [...]}}
    provenance: {log: ..., heldout_score: ..., heldout_rmse: {tip_mm: ...}, train_fraction: 0.8}

``load_model`` reads both; softenvs.loop.model checks a loop file against its adapter.
"""

from __future__ import annotations

import dataclasses
import datetime
from pathlib import Path

import numpy as np
import yaml

FORMAT = "softenvs-model/1"


def _plain(x):
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    return x


def robot_to_dict(robot) -> dict:
    d = dataclasses.asdict(robot)
    return _plain(d)


def robot_from_dict(cls, seg_cls, d: dict):
    d = dict(d)
    segs = tuple(seg_cls(**s) for s in d.pop("segments"))
    return cls(segments=segs, **d)


def save_model(path, env_id: str, robot, measurement, effects, provenance: dict | None = None):
    doc = {
        "format": FORMAT,
        "env": env_id,
        "robot": robot_to_dict(robot),
        "measurement": _plain(measurement.to_dict()),
        "effects": {e.name: _plain(e.to_dict()) for e in effects},
        "provenance": _plain({"created": datetime.datetime.now(datetime.timezone.utc)
                              .isoformat(timespec="seconds"), **(provenance or {})}),
    }
    _record_plugins(doc, effects)
    from .outputs import write_text

    return write_text(path, yaml.safe_dump(doc, sort_keys=False))


def _record_plugins(doc: dict, effects) -> None:
    """``plugins: {effect: {origin, plugin}}`` for the effects a plugin brought (softenvs.plugins):
    where each came from, so that loading the file without it can name the --plugin to pass."""
    from .plugins import model_file_plugins

    rec = model_file_plugins(effects)
    if rec:
        doc["plugins"] = _plain(rec)


def check_plugins(doc: dict, where: str) -> None:
    """Every effect of the file that a plugin brought is registered now; one-line ValueError
    naming the effect and the --plugin to pass otherwise. Imports nothing (the file's recorded
    origin is only quoted)."""
    from .effects.base import registry_for
    from .registration import ENVS

    rec = doc.get("plugins") or {}
    if not isinstance(rec, dict):
        raise ValueError(f"{where}: 'plugins' must be a mapping, got {type(rec).__name__}")
    kind = getattr(ENVS[doc["env"]], "effect_kind", None)
    known = registry_for(kind) if kind else {}
    for name in doc["effects"]:
        if name in known or name not in rec:
            continue
        r = rec[name] if isinstance(rec[name], dict) else {}
        arg, origin = r.get("plugin"), r.get("origin", "?")
        how = (f"pass --plugin {arg} (Python: softenvs.load_plugin({str(arg)!r}))" if arg else
               f"install the distribution that provides it ({origin})")
        raise ValueError(f"{where}: effect {name!r} comes from the plugin {origin}, which is not "
                         f"loaded; {how}")


def save_loop_model(path, env_id: str, nominal: dict, effects, provenance: dict | None = None):
    """A channel-loop robot's model file: nominal parameter values and effects (module doc)."""
    doc = {
        "format": FORMAT,
        "env": env_id,
        "nominal": _plain({str(k): float(v) for k, v in nominal.items()}),
        "effects": {e.name: _plain(e.to_dict()) for e in effects},
        "provenance": _plain({"created": datetime.datetime.now(datetime.timezone.utc)
                              .isoformat(timespec="seconds"), **(provenance or {})}),
    }
    _record_plugins(doc, effects)
    from .outputs import write_text

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    return write_text(path, yaml.safe_dump(doc, sort_keys=False))


def is_loop_model(doc: dict) -> bool:
    """True for a channel-loop robot's file (``nominal`` instead of ``robot``)."""
    return "nominal" in doc and "robot" not in doc


def load_model(path, env: str | None = None) -> dict:
    """Read and check a model file (either variant); ``env``: the env it must belong to.
    One-line FileNotFoundError / ValueError naming the file otherwise."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"model file {p} does not exist")
    try:
        doc = yaml.safe_load(read_text_utf8(p))
    except yaml.YAMLError as exc:
        raise ValueError(f"{p}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ValueError(f"{p}: not a softenvs model file (expected format: {FORMAT})")
    keys = ("env", "nominal", "effects") if is_loop_model(doc) else ("env", "robot",
                                                                      "measurement", "effects")
    for key in keys:
        if key not in doc:
            raise ValueError(f"{p}: missing key {key!r}")
    for key in keys[1:]:
        if not isinstance(doc[key], dict):
            raise ValueError(f"{p}: {key!r} must be a mapping, got {type(doc[key]).__name__}")
    if env is not None and doc["env"] != env:
        raise ValueError(f"{p} is a model of {doc['env']}, not {env}")
    validate_model(doc, p)
    return doc


def read_text_utf8(path) -> str:
    """A model file's text as UTF-8 (BOM dropped); one-line ValueError naming the file otherwise
    (``softenvs.logs.read_text``)."""
    from .logs import read_text

    return read_text(path, ValueError)


#: the measurement mapping of a pneumatic model file: field -> (length or None, lo, hi, unit)
MEASUREMENT_FIELDS = {"translation_m": (3, -10.0, 10.0, "m"),
                      "rotvec_rad": (3, -2 * np.pi, 2 * np.pi, "rad"),
                      "noise_m": (None, 0.0, 0.01, "m")}


def validate_model(doc: dict, path) -> None:
    """Check every value of a parsed model file (softenvs.validate): the env a known id; for a
    pneumatic file the robot (each spec field's range), the measurement and the effects (each
    parameter against its Param bounds); for a loop file the
    effects mappings (nominal values and effect ranges: softenvs.loop.model.read); the provenance a
    mapping.
    One-line ValueError naming the file, the field, the value and the allowed range."""
    from .registration import ENVS
    from .validate import check_number, check_vector, spec_from_mapping

    where = str(path)
    if doc["env"] not in ENVS:
        raise ValueError(f"{where}: env={doc['env']!r} is not a known env; known: "
                         f"{', '.join(ENVS)}")
    prov = doc.get("provenance")
    if prov is not None and not isinstance(prov, dict):
        raise ValueError(f"{where}: 'provenance' must be a mapping, got {type(prov).__name__}")
    if prov and "train_fraction" in prov:
        check_number(where, "provenance.train_fraction", prov["train_fraction"], 0.0, 1.0,
                     lo_open=True, hi_open=True)
    for name, params in doc["effects"].items():
        if params is not None and not isinstance(params, dict):
            raise ValueError(f"{where}: effects.{name}: parameters must be a mapping, got "
                             f"{params!r}")
    check_plugins(doc, where)
    if is_loop_model(doc):  # nominal values against the adapter's bounds: loop.model.read
        return
    from .envs.base import parse_effects
    from .robots.pneumatic import spec as pspec

    robot = spec_from_mapping(pspec.RobotSpec, doc["robot"], where, "robot.",
                              {"segments": (pspec.SegmentSpec, True)})
    meas = doc["measurement"]
    unknown = sorted(str(k) for k in set(meas) - set(MEASUREMENT_FIELDS))
    if unknown:
        raise ValueError(f"{where}: measurement: unknown field(s) {unknown}; known: "
                         f"{sorted(MEASUREMENT_FIELDS)}")
    for k, (n, lo, hi, unit) in MEASUREMENT_FIELDS.items():
        if k in meas:
            if n is None:
                check_number(where, f"measurement.{k}", meas[k], lo, hi, unit)
            else:
                check_vector(where, f"measurement.{k}", meas[k], n, lo, hi, unit)
    for name, params in doc["effects"].items():
        try:
            parse_effects({name: params}, robot)
        except (ValueError, TypeError) as exc:
            raise ValueError(f"{where}: effects.{name}: {str(exc).splitlines()[0]}") from None
