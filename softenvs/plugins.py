"""A user's own effects as plugins: a Python file or module whose ``@register``-ed ``Effect``
subclasses join the registries like the package's own (softenvs.effects.base documents the API:
``name``, ``params`` of ``Param``, ``robots``, the hooks; everything else has a default).

Three ways in:

* ``load_plugin(path_or_module)`` (also ``softenvs.load_plugin``) in Python;
* ``--plugin FILE_OR_MODULE`` (repeatable) on ``softenvs synth``, ``replay``, ``compare``,
  ``calibrate``, ``diagnose`` and ``demo``;
* installed distributions declaring the entry-point group ``softenvs.effects`` (each entry a
  module, imported on the first registry lookup; softenvs.effects.base.load_entry_points).

Loading a plugin runs its code: that is what the user asks for. A model file that uses a
plugin's effect records where it came from (``plugins`` mapping); loading that file never imports
anything, and without the plugin loaded it fails in one line naming the effect and the
``--plugin`` to pass. A plugin that fails to import, registers no effect, or whose hooks raise,
return NaN or an array of the wrong shape gives a one-line ``PluginError`` naming it.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
from pathlib import Path

from .effects.base import (HOOKS, KIND_REGISTRY, Effect, Param, PluginError, load_all,
                           mark_new)

#: source as given -> the effect classes it registered (in load order)
_LOADED: dict[str, list[type[Effect]]] = {}


def _is_file(source: str) -> bool:
    return source.endswith(".py") or "/" in source or "\\" in source


def _origin(source: str) -> str:
    return str(Path(source).resolve()) if _is_file(source) else source


def plugin_argument(cls: type[Effect]) -> str | None:
    """What to pass as ``--plugin`` to get ``cls`` back (its file or module); None for the
    package's own effects and for installed entry points (they load by themselves)."""
    origin = cls.origin
    if origin is None or origin.startswith("entry point "):
        return None
    return origin


def _check_class(cls: type[Effect], origin: str) -> None:
    """A plugin class's declarations, checked once at load (one line naming the plugin)."""
    where = f"plugin {origin}: effect {cls.name!r}"
    if not isinstance(cls.params, tuple) or not all(isinstance(p, Param) for p in cls.params):
        raise PluginError(f"{where}: params must be a tuple of softenvs.effects.Param")
    if not isinstance(cls.robots, tuple) or not all(isinstance(k, str) for k in cls.robots):
        raise PluginError(f"{where}: robots must be a tuple of robot kinds, e.g. "
                          "('pneumatic',)")
    if not cls.hooks():
        raise PluginError(f"{where}: implements none of the hooks {', '.join(HOOKS)}")
    for p in cls.params:
        try:
            p.array(p.default)
        except ValueError as exc:
            raise PluginError(f"{where}: parameter default: {exc}") from None
    try:
        cls.stage_of()
    except Exception as exc:  # noqa: BLE001 - a user's class attribute
        raise PluginError(f"{where}: stage must be a number ({exc})") from None


def load_plugin(source) -> list[type[Effect]]:
    """Import a plugin (a ``.py`` file path, or an importable module name) and return the effect
    classes it registered; loading the same source again returns them without re-running it.
    PluginError (one line naming the plugin) if it cannot be imported or registers none."""
    source = str(source)
    key = _origin(source)
    if key in _LOADED:
        return list(_LOADED[key])
    if _is_file(source):
        path = Path(source)
        if not path.is_file():
            raise PluginError(f"plugin {source}: no such file")
        digest = hashlib.blake2b(str(path.resolve()).encode(), digest_size=6).hexdigest()
        modname = f"softenvs_plugin_{path.stem}_{digest}"
    else:
        modname, path = source, None
    load_all()  # the built-ins (and installed plugins) first: a plugin adds to them
    before = {k: dict(v) for k, v in dict.items(KIND_REGISTRY)}
    try:
        if path is not None:
            spec = importlib.util.spec_from_file_location(modname, path)
            if spec is None or spec.loader is None:
                raise PluginError(f"plugin {source}: not a Python file")
            mod = importlib.util.module_from_spec(spec)
            sys.modules[modname] = mod
            try:
                spec.loader.exec_module(mod)
            except BaseException:
                sys.modules.pop(modname, None)
                raise
        else:
            importlib.import_module(modname)
    except PluginError:
        raise
    except Exception as exc:  # the plugin's own code: any error, reported in one line
        msg = str(exc).splitlines()[0] if str(exc) else ""
        raise PluginError(f"plugin {source}: cannot be imported: {type(exc).__name__}: "
                          f"{msg}") from None
    new = mark_new(before, key)
    new = list(dict.fromkeys(new))
    if not new:
        raise PluginError(f"plugin {source}: registers no effect (decorate an Effect subclass "
                          "with @softenvs.effects.register)")
    for cls in new:
        try:
            _check_class(cls, key)
        except PluginError:
            for kind in cls.robots:
                dict.get(KIND_REGISTRY, kind, {}).pop(cls.name, None)
            raise
    _LOADED[key] = new
    return list(new)


def loaded_sources() -> list[str]:
    """The plugins loaded in this process (origins: absolute paths or module names), for
    worker processes to load too."""
    return list(_LOADED)


def ensure_loaded(sources) -> None:
    """``load_plugin`` each of ``sources`` not loaded yet (in a worker process)."""
    for s in sources or ():
        load_plugin(s)


def load_plugins(sources) -> list[type[Effect]]:
    """``load_plugin`` for each of ``sources`` (the CLI's repeated ``--plugin``)."""
    out = []
    for s in sources or ():
        out.extend(load_plugin(s))
    return out


def model_file_plugins(effects) -> dict:
    """{effect name: {origin, plugin}} for the plugin effects among ``effects`` (instances):
    what a model file records so that loading it can say which ``--plugin`` to pass."""
    out = {}
    for e in effects:
        cls = type(e)
        if cls.origin is not None:
            out[e.name] = {"origin": cls.origin, "plugin": plugin_argument(cls)}
    return out


__all__ = ["load_plugin", "load_plugins", "loaded_sources", "ensure_loaded", "plugin_argument",
           "model_file_plugins", "PluginError"]
