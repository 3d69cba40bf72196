"""Fitted model files (YAML): what ``calibrate`` writes and ``gym.make(ID, model=FILE)`` loads.

Format ``softenvs-model/1``::

    format: softenvs-model/1
    env: SoftPneumatic2Seg-v0
    robot: {base_length: 0.035, ..., segments: [{EI: 0.00027, chamber_area: 8e-06, ...}, ...]}
    measurement: {translation_m: [x, y, z], rotvec_rad: [rx, ry, rz], noise_m: 5e-05}
    effects: {creep: {fraction: 0.35, tau_s: 0.5, ...}, delay: {delay_s: 0.5}}
    provenance: {log: ..., created: ..., heldout_rmse_mm: ..., softenvs: 0.1.0}

Every quantity is SI (m, kg, N m^2, rad, s) except where an effect's parameter states bar or deg.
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


def load_model(path) -> dict:
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"model file {p} does not exist")
    try:
        doc = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        raise ValueError(f"{p}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise ValueError(f"{p}: not a softenvs model file (expected format: {FORMAT})")
    for key in ("env", "robot", "measurement", "effects"):
        if key not in doc:
            raise ValueError(f"{p}: missing key {key!r}")
    return doc
