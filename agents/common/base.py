"""An sklearn-style estimator base with reproducible seeding and self-describing files.

Contract (as in scikit-learn): ``__init__`` only stores its keyword arguments under the same
names; ``fit(...)`` learns attributes whose names end in ``_`` and returns ``self``;
``get_params``/``set_params`` read and write the constructor arguments; ``clone(est)`` gives an
unfitted copy with the same parameters.

Files: ``save(path)`` writes one ``torch.save`` file holding the class name, the parameters, the
learned state (numpy arrays, torch module weights, nested estimators) and the provenance (log
source, seed, softenvs version, date); ``load(path)`` (or ``Class.load``) reads it back with
``torch.load(weights_only=True)``, so loading never executes pickled code.
"""

from __future__ import annotations

import contextlib
import copy
import datetime as _dt
import importlib
import inspect
from pathlib import Path

import numpy as np
import torch

FORMAT = "softenvs-agents/1"


def _softenvs_version() -> str:
    try:
        import softenvs

        return str(softenvs.__version__)
    except Exception:  # pragma: no cover - the package is always installed in this repo
        return "unknown"


class NotFittedError(RuntimeError):
    """Raised when an estimator is used before ``fit``."""


@contextlib.contextmanager
def seeded(random_state: int | None):
    """Seed torch, and make torch's algorithms deterministic for the duration of the block.

    Yields a numpy Generator seeded with ``random_state`` (batch order, splits, restarts)."""
    seed = 0 if random_state is None else int(random_state)
    prev_det = torch.are_deterministic_algorithms_enabled()
    prev_warn = torch.is_deterministic_algorithms_warn_only_enabled()
    torch.manual_seed(seed)
    torch.use_deterministic_algorithms(True, warn_only=True)
    try:
        yield np.random.default_rng(seed)
    finally:
        torch.use_deterministic_algorithms(prev_det, warn_only=prev_warn)


def _encode(v):
    """Learned state -> what ``torch.load(weights_only=True)`` accepts."""
    if isinstance(v, BaseEstimator):
        return {"__estimator__": v._payload()}
    if isinstance(v, torch.nn.Module):
        return {"__module__": {k: t.detach().clone() for k, t in v.state_dict().items()}}
    if isinstance(v, np.ndarray):
        if v.dtype == object:
            raise TypeError("object arrays cannot be saved")
        return {"__ndarray__": torch.from_numpy(np.ascontiguousarray(v).copy())}
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, dict):
        return {"__dict__": [(_encode(k), _encode(x)) for k, x in v.items()]}
    if isinstance(v, tuple):
        return {"__tuple__": [_encode(x) for x in v]}
    if isinstance(v, list):
        return [_encode(x) for x in v]
    if v is None or isinstance(v, torch.Tensor):
        return v
    for t in (bool, int, float, str):  # plain builtins only (e.g. torch.__version__ is a str
        if isinstance(v, t):  # subclass the safe unpickler rejects)
            return t(v)
    raise TypeError(f"cannot save a value of type {type(v).__name__}")


def _decode(v):
    if isinstance(v, dict):
        if "__estimator__" in v:
            return _from_payload(v["__estimator__"])
        if "__module__" in v:
            return _ModuleState(v["__module__"])
        if "__ndarray__" in v:
            return v["__ndarray__"].numpy().copy()
        if "__dict__" in v:
            return {_decode(k): _decode(x) for k, x in v["__dict__"]}
        if "__tuple__" in v:
            return tuple(_decode(x) for x in v["__tuple__"])
        return {k: _decode(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_decode(x) for x in v]
    return v


class _ModuleState:
    """Weights of a torch module read from a file, loaded once the module is rebuilt."""

    def __init__(self, state):
        self.state = state


def _from_payload(payload: dict) -> "BaseEstimator":
    if payload.get("format") != FORMAT:
        raise ValueError(f"not a {FORMAT} payload (format {payload.get('format')!r})")
    mod, _, name = payload["class"].rpartition(".")
    cls = getattr(importlib.import_module(mod), name)
    est = cls(**_decode(payload["params"]))
    state = _decode(payload["state"])
    modules = {k: v for k, v in state.items() if isinstance(v, _ModuleState)}
    for k, v in state.items():
        if k not in modules:
            setattr(est, k, v)
    est._rebuild()
    for k, v in modules.items():
        getattr(est, k).load_state_dict(v.state)
        getattr(est, k).eval()
    return est


def load(path) -> "BaseEstimator":
    """Read any estimator written by ``BaseEstimator.save``."""
    payload = torch.load(Path(path), map_location="cpu", weights_only=True)
    return _from_payload(payload)


def clone(est: "BaseEstimator") -> "BaseEstimator":
    """An unfitted estimator of the same class with deep copies of the same parameters."""
    return type(est)(**copy.deepcopy(est.get_params()))


class BaseEstimator:
    """Base of every agent. Subclasses define ``__init__(self, *, a=..., b=...)`` storing each
    argument as ``self.a = a``; learned attributes end in ``_``; torch modules learned as
    attributes ending in ``_`` are re-created by ``_rebuild`` before their weights are loaded."""

    @classmethod
    def _param_names(cls) -> list[str]:
        sig = inspect.signature(cls.__init__)
        return [p.name for p in sig.parameters.values()
                if p.name != "self" and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]

    def get_params(self, deep: bool = False) -> dict:
        """Constructor arguments by name (``deep`` is accepted for sklearn compatibility)."""
        return {k: getattr(self, k) for k in self._param_names()}

    def set_params(self, **params) -> "BaseEstimator":
        names = set(self._param_names())
        for k, v in params.items():
            if k not in names:
                raise ValueError(f"{type(self).__name__} has no parameter {k!r}")
            setattr(self, k, v)
        return self

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({args})"

    # ----------------------------------------------------------------- learned state
    def _learned(self) -> dict:
        return {k: v for k, v in vars(self).items() if k.endswith("_") and not k.startswith("_")}

    def is_fitted(self) -> bool:
        return bool(self._learned())

    def _check_fitted(self) -> None:
        if not self.is_fitted():
            raise NotFittedError(f"{type(self).__name__} is not fitted; call fit first")

    def _rebuild(self) -> None:
        """Re-create learned torch modules (shapes from learned attributes) before loading."""

    def _provenance(self, source: dict | None = None, n_samples: int | None = None) -> dict:
        return {"source": source or {}, "random_state": getattr(self, "random_state", None),
                "softenvs_version": _softenvs_version(), "torch_version": str(torch.__version__),
                "numpy_version": np.__version__, "n_samples": n_samples,
                "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}

    def _payload(self) -> dict:
        self._check_fitted()
        return {"format": FORMAT, "class": f"{type(self).__module__}.{type(self).__qualname__}",
                "params": _encode(self.get_params()), "state": _encode(self._learned())}

    def save(self, path) -> Path:
        """Write parameters, learned weights and provenance to ``path`` (one file)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        torch.save(self._payload(), path)
        return path

    @classmethod
    def load(cls, path) -> "BaseEstimator":
        est = load(path)
        if not isinstance(est, cls):
            raise TypeError(f"{path}: holds a {type(est).__name__}, not a {cls.__name__}")
        return est


def module_weights(est: BaseEstimator) -> dict[str, np.ndarray]:
    """Every learned array of an estimator (module weights included, nested estimators
    flattened), keyed by dotted name: for comparing fits."""
    out: dict[str, np.ndarray] = {}

    def walk(prefix, v):
        if isinstance(v, BaseEstimator):
            for k, x in v._learned().items():
                walk(f"{prefix}{k}.", x)
        elif isinstance(v, torch.nn.Module):
            for k, t in v.state_dict().items():
                out[prefix + k] = t.detach().cpu().numpy().copy()
        elif isinstance(v, np.ndarray) and v.dtype != object:
            out[prefix.rstrip(".")] = v.copy()
        elif isinstance(v, (list, tuple)):
            for i, x in enumerate(v):
                walk(f"{prefix}{i}.", x)

    walk("", est)
    return out


__all__ = ["BaseEstimator", "NotFittedError", "clone", "load", "seeded", "module_weights",
           "FORMAT"]
