"""The measurement loop (synth -> calibrate -> diagnose) for robots outside the flagship's
pneumatic machinery, over measured channels (softenvs.loop.generic).

Entry points: ``adapter_for(env_id)`` -> the robot's LoopAdapter (``load_log(path)``,
``synth(n_commands, seed, effects)``), ``generic.calibrate(log, adapter, effects)``,
``generic.diagnose(log, adapter)``; model files (``softenvs-model/1`` with the fitted nominal
values: ``model.save_fit``, ``model.read``, ``model.env_setup`` for the envs' ``model=``) and
``compare.compare`` (per-channel errors and the HTML report of ``softenvs compare``).
"""

from __future__ import annotations

from collections.abc import Mapping

from . import generic
from .generic import calibrate, diagnose
from ..registration import ENVS, resolve


class _Adapters(Mapping):
    """env id -> "module:class" of its adapter: the ``loop`` of every softenvs.registration entry
    that has one (read live, so a newly registered robot is here too)."""

    def __getitem__(self, env_id: str) -> str:
        entry = ENVS.get(env_id)
        if entry is None or entry.loop is None:
            raise KeyError(env_id)
        return entry.loop

    def __iter__(self):
        return iter([env_id for env_id, entry in ENVS.items() if entry.loop is not None])

    def __len__(self) -> int:
        return sum(1 for _ in self)

    def __repr__(self) -> str:
        return repr(dict(self))


#: env id -> "module:class" of its adapter (imported on demand)
ADAPTERS = _Adapters()


def adapter_for(env_id: str):
    """The loop adapter of an environment id; ValueError if the env has none."""
    if env_id not in ADAPTERS:
        raise ValueError(f"no measurement-loop adapter for {env_id!r}; available: "
                         f"{sorted(ADAPTERS)}")
    try:
        cls = resolve(ADAPTERS[env_id])
    except ModuleNotFoundError as e:
        raise ValueError(f"the loop adapter of {env_id!r} is not available ({e})") from None
    return cls()


__all__ = ["adapter_for", "calibrate", "diagnose", "generic", "ADAPTERS"]
