"""Model files of the channel-loop robots: a calibration's result as ``softenvs-model/1``.

``calibrate`` writes the fitted nominal parameters (``LoopAdapter.nominal``, in their units) and
effects with ``softenvs.modelfile.save_loop_model``; ``read(path, adapter)`` checks a file
against the robot's adapter and returns what ``gym.make(ID, model=FILE)``, ``softenvs replay``
and ``softenvs compare`` rebuild the simulator from; ``env_setup`` is the envs' ``model=``
argument. One loader for every robot: ``softenvs.modelfile.load_model``.
"""

from __future__ import annotations

import numpy as np

from ..modelfile import is_loop_model, load_model, save_loop_model


def save_fit(path, fit, log_path: str, train_fraction: float, rounds=()):
    """Write a CalibResult (softenvs.loop.generic) as a model file; returns its path.
    ``log_path``: the log's path, or a list of the paths of several logs fitted together
    (provenance ``logs``: each one's path, held-out score and errors)."""
    several = isinstance(log_path, (list, tuple))
    prov = {**({"logs": [{"path": str(p), **r} for p, r in zip(log_path, fit.logs)]} if several
               else {"log": str(log_path)}), "train_fraction": float(train_fraction),
            "heldout_score": float(fit.heldout_score), "train_score": float(fit.train_score),
            "heldout_rmse": {k: float(v) for k, v in fit.heldout_rmse.items()},
            "params": fit.params, "unidentified": list(fit.flags), "rounds": list(rounds)}
    return save_loop_model(path, fit.env, fit.nominal, fit.effects, prov)


def read(path, adapter) -> tuple[dict, dict, dict]:
    """(nominal values, effect parameters {name: {param: value}}, provenance) of a model file
    of ``adapter.env_id``, checked: the env, every nominal name known and its value finite and
    within the parameter's bounds (missing ones take their start value), every effect one the
    robot supports and its parameters valid. One-line ValueError naming the file otherwise."""
    doc = load_model(path, adapter.env_id)
    if not is_loop_model(doc):
        raise ValueError(f"{path}: a model file of {adapter.env_id} needs a 'nominal' mapping "
                         "(the channel loop's fitted parameters), not 'robot'")
    defs = {p.name: p for p in adapter.nominal}
    bad = sorted(set(doc["nominal"]) - set(defs))
    if bad:
        raise ValueError(f"{path}: unknown nominal parameter(s) {bad} for {adapter.env_id}; "
                         f"known: {list(defs)}")
    nominal = {}
    for name, p in defs.items():
        v = doc["nominal"].get(name, p.start)
        try:
            v = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"{path}: nominal {name} must be a number, got {v!r}") from None
        if not np.isfinite(v) or not p.lo <= v <= p.hi:
            raise ValueError(f"{path}: nominal {name}={v!r} outside [{p.lo}, {p.hi}] {p.unit}")
        nominal[name] = v
    known = adapter.candidates()
    effects = {}
    for name, params in doc["effects"].items():
        if name not in known:
            raise ValueError(f"{path}: unknown effect {name!r} for {adapter.env_id}; known: "
                             f"{known}")
        if params is not None and not isinstance(params, dict):
            raise ValueError(f"{path}: effect {name!r}: parameters must be a mapping")
        try:
            adapter.make_effect(name, dict(params or {}))
        except (ValueError, TypeError) as e:
            raise ValueError(f"{path}: effect {name!r}: {str(e).splitlines()[0]}") from None
        effects[name] = dict(params or {})
    return nominal, effects, dict(doc.get("provenance") or {})


def merge_effects(file_effects: dict, effects) -> dict:
    """The file's effects with the env's ``effects`` argument on top: a mapping overrides by
    name, names (a list or one string) are added with the effect's defaults where the file does
    not already have them ("all" is not taken next to a model file)."""
    out = {n: dict(v) for n, v in file_effects.items()}
    if effects is None:
        return out
    if isinstance(effects, str):
        if effects == "all":
            raise ValueError("effects='all' cannot be combined with model=; name the effects")
        effects = [effects]
    if isinstance(effects, dict):
        for n, v in effects.items():
            if v is not None and not isinstance(v, dict):
                raise ValueError(f"effect {n!r}: parameters must be a mapping, got {v!r}")
            out[str(n)] = dict(v or {})
        return out
    if isinstance(effects, (list, tuple)):
        for n in effects:
            if not isinstance(n, str):
                raise ValueError("with model=, effects must be names or a mapping, not "
                                 f"{type(n).__name__}")
            out.setdefault(n, {})
        return out
    raise ValueError(f"effects must be None, a list of names or a mapping; got {effects!r}")


def env_setup(model, adapter, effects, backend: str = "sim"):
    """An env's ``model=FILE``: (fitted robot spec, simulator factory) for ``adapter`` (built on
    the env's nominal robot), the file's effects merged with ``effects`` (merge_effects)."""
    from ..envs.base import parse_effects

    if backend != "sim":
        raise ValueError("model= configures the simulator; it cannot be used with "
                         f"backend={backend!r}")
    nominal, file_eff, _ = read(model, adapter)
    robot = adapter.fitted_robot(nominal)
    eff = merge_effects(file_eff, effects)
    parse_effects(eff, robot)  # one-line ValueError for bad names / parameters now

    def make():
        return adapter.make_sim(nominal, parse_effects(eff, robot))

    return robot, make


__all__ = ["save_fit", "read", "merge_effects", "env_setup"]
