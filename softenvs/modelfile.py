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
    Path(path).write_text(yaml.safe_dump(doc, sort_keys=False))
    return Path(path)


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
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(yaml.safe_dump(doc, sort_keys=False))
    return Path(path)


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
        doc = yaml.safe_load(p.read_text())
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
    return doc
