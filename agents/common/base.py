"""An sklearn-style estimator base with reproducible seeding and self-describing files.

Contract (as in scikit-learn): ``__init__`` only stores its keyword arguments under the same
names; ``fit(...)`` learns attributes whose names end in ``_`` and returns ``self``;
``get_params``/``set_params`` read and write the constructor arguments; ``clone(est)`` gives an
unfitted copy with the same parameters.

Files: ``save(path)`` writes one ``torch.save`` file holding the estimator's registry name (e.g.
``"seed000.SequenceIK"``), the parameters, the learned state (numpy arrays, torch module weights,
nested estimators) and the provenance (log source, seed, softenvs version, date). ``load(path)``
(or ``Class.load``) reads it with ``torch.load(weights_only=True)`` (tensors and plain builtins
only), looks the name up in the registry of ``BaseEstimator`` subclasses (filled as they are
defined; the project's own estimator modules, a fixed list, are imported on a miss), checks the
parameters against that class's ``__init__`` and then builds the state: a file never names a
module to import or a function to call. Files that store the older ``"module.Qualname"`` load
when it is one of the registered classes. Refusals are one-line ``ValueError``s naming the file.
"""

from __future__ import annotations

import contextlib
import copy
import datetime as _dt
import importlib
import inspect
import pickle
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


def _decode(v, source: str = "payload"):
    if isinstance(v, dict):
        if "__estimator__" in v:
            return _from_payload(v["__estimator__"], source)
        if "__module__" in v:
            return _ModuleState(v["__module__"])
        if "__ndarray__" in v:
            return v["__ndarray__"].numpy().copy()
        if "__dict__" in v:
            return {_decode(k, source): _decode(x, source) for k, x in v["__dict__"]}
        if "__tuple__" in v:
            return tuple(_decode(x, source) for x in v["__tuple__"])
        return {k: _decode(x, source) for k, x in v.items()}
    if isinstance(v, list):
        return [_decode(x, source) for x in v]
    return v


class _ModuleState:
    """Weights of a torch module read from a file, loaded once the module is rebuilt."""

    def __init__(self, state):
        self.state = state


_REGISTRY: dict[str, type] = {}
"""Registry name -> estimator class: every ``BaseEstimator`` subclass, added as it is defined."""

_BY_PATH: dict[str, str] = {}
"""``"module.Qualname"`` (what files stored before the registry) -> registry name."""

_ESTIMATOR_MODULES = ("common.estimator", "seed000.ik", "seed000.baselines", "seed000.crosstalk",
                      "seed000.rscc", "seed001.nets", "seed002.model", "seed003.model",
                      "seed004.poly")
"""The project's modules that define estimators (under softenvs.agents), imported on a miss."""


def _one_line(exc: BaseException) -> str:
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    for ln in lines:  # torch's weights_only refusal: the line that names the blocked global
        if "GLOBAL" in ln:
            return ln
    return lines[0] if lines else type(exc).__name__


def _registry_name(cls: type) -> str:
    """``seed000.SequenceIK`` for a class of softenvs.agents.seed000.*, else module.Qualname."""
    mod = cls.__module__
    for prefix in ("softenvs.agents.", "agents."):
        if mod.startswith(prefix):
            return f"{mod[len(prefix):].split('.')[0]}.{cls.__qualname__}"
    return f"{mod}.{cls.__qualname__}"


def _origin(cls: type) -> tuple[str, str]:
    mod = cls.__module__
    return (mod[len("softenvs."):] if mod.startswith("softenvs.agents.") else mod), cls.__qualname__


def _register(cls: type, name: str | None) -> None:
    name = name or _registry_name(cls)
    old = _REGISTRY.get(name)
    if old is not None and _origin(old) != _origin(cls):  # same origin: a reload or re-definition
        raise TypeError(f"estimator name {name!r} is taken by {old.__module__}.{old.__qualname__}")
    cls._estimator_name = name
    _REGISTRY[name] = cls
    path = f"{cls.__module__}.{cls.__qualname__}"
    _BY_PATH[path] = name
    if path.startswith("softenvs.agents."):  # files written before agents/ moved under softenvs
        _BY_PATH[path[len("softenvs."):]] = name


def estimator_class(name, source: str = "payload") -> type:
    """The registered estimator class of ``name`` (a registry name or a registered class's old
    ``module.Qualname``); ValueError naming ``source`` otherwise. Imports nothing a file names."""
    if not isinstance(name, str):
        raise ValueError(f"{source}: the estimator name must be a string, not "
                         f"{type(name).__name__}")
    if name not in _REGISTRY and name not in _BY_PATH:
        for mod in _ESTIMATOR_MODULES:
            importlib.import_module(f"softenvs.agents.{mod}")
    cls = _REGISTRY.get(_BY_PATH.get(name, name))
    if cls is None:
        shown = name if len(name) <= 80 else name[:77] + "..."
        raise ValueError(f"{source}: {shown!r} is not a registered estimator; known: "
                         f"{', '.join(sorted(_REGISTRY))}")
    return cls


def _check_params(cls: type, params, source: str) -> None:
    """``params`` must be keyword arguments of ``cls.__init__``: no unknown key, none missing."""
    if not isinstance(params, dict) or not all(isinstance(k, str) for k in params):
        raise ValueError(f"{source}: the parameters of {cls._estimator_name} must be a mapping "
                         "of names")
    sig = [p for p in inspect.signature(cls.__init__).parameters.values() if p.name != "self"]
    named = [p for p in sig if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
    names = {p.name for p in named}
    if not any(p.kind is p.VAR_KEYWORD for p in sig):
        for k in params:
            if k not in names:
                shown = k if len(k) <= 80 else k[:77] + "..."
                raise ValueError(f"{source}: {cls._estimator_name} has no parameter {shown!r}")
    for p in named:
        if p.default is p.empty and p.name not in params:
            raise ValueError(f"{source}: {cls._estimator_name} needs the parameter {p.name!r}")


def _from_payload(payload, source: str = "payload") -> "BaseEstimator":
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        fmt = payload.get("format") if isinstance(payload, dict) else type(payload).__name__
        raise ValueError(f"{source}: not a {FORMAT} payload (format {fmt!r})")
    cls = estimator_class(payload.get("class"), source)  # before anything is built
    try:
        params = _decode(payload.get("params"), source)
        _check_params(cls, params, source)  # before the state (nested estimators) is built
        state = _decode(payload.get("state"), source)
    except (TypeError, KeyError, AttributeError, RuntimeError) as exc:
        raise ValueError(f"{source}: malformed {cls._estimator_name} data "
                         f"({_one_line(exc)})") from exc
    if not isinstance(state, dict) or not state:
        raise ValueError(f"{source}: {cls._estimator_name} has no learned state")
    for k in state:
        if not (isinstance(k, str) and k.isidentifier() and k.endswith("_")
                and not k.startswith("_")):
            raise ValueError(f"{source}: {k!r} is not a learned attribute (name_ ending in _)")
    try:
        est = cls(**params)
        modules = {k: v for k, v in state.items() if isinstance(v, _ModuleState)}
        for k, v in state.items():
            if k not in modules:
                setattr(est, k, v)
        est._rebuild()
        for k, v in modules.items():
            module = getattr(est, k, None)
            if not isinstance(module, torch.nn.Module):
                raise ValueError(f"{cls._estimator_name} rebuilds no torch module {k!r}")
            module.load_state_dict(v.state)
            module.eval()
    except (TypeError, ValueError, KeyError, IndexError, AttributeError, RuntimeError) as exc:
        raise ValueError(f"{source}: cannot rebuild {cls._estimator_name} "
                         f"({_one_line(exc)})") from exc
    return est


def load(path) -> "BaseEstimator":
    """Read any estimator written by ``BaseEstimator.save`` (module docstring: what it refuses)."""
    path = Path(path)
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except (FileNotFoundError, IsADirectoryError, PermissionError):
        raise
    except (pickle.UnpicklingError, RuntimeError, EOFError, ValueError, TypeError,
            AttributeError, ImportError, KeyError, IndexError, OSError) as exc:
        raise ValueError(f"{path}: not a softenvs estimator file of plain weights "
                         f"({_one_line(exc)})") from None
    return _from_payload(payload, str(path))


def clone(est: "BaseEstimator") -> "BaseEstimator":
    """An unfitted estimator of the same class with deep copies of the same parameters."""
    return type(est)(**copy.deepcopy(est.get_params()))


class BaseEstimator:
    """Base of every agent. Subclasses define ``__init__(self, *, a=..., b=...)`` storing each
    argument as ``self.a = a``; learned attributes end in ``_``; torch modules learned as
    attributes ending in ``_`` are re-created by ``_rebuild`` before their weights are loaded.

    Every subclass joins the estimator registry (what ``load`` may construct) under
    ``_registry_name`` (``seed000.SequenceIK`` in softenvs.agents), or under the class keyword
    ``estimator_name="lab.Name"``."""

    _estimator_name = "BaseEstimator"

    def __init_subclass__(cls, estimator_name: str | None = None, **kwargs):
        super().__init_subclass__(**kwargs)
        _register(cls, estimator_name)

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
        return {"format": FORMAT, "class": type(self)._estimator_name,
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


__all__ = ["BaseEstimator", "NotFittedError", "clone", "estimator_class", "load", "seeded",
           "module_weights", "FORMAT"]
