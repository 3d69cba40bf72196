"""The measurement loop (synth -> calibrate -> diagnose) for robots outside the flagship's
pneumatic machinery, over measured channels (softenvs.loop.generic).

Entry points: ``adapter_for(env_id)`` -> the robot's LoopAdapter (``load_log(path)``,
``synth(n_commands, seed, effects)``), ``generic.calibrate(log, adapter, effects)``,
``generic.diagnose(log, adapter)``; model files (``softenvs-model/1`` with the fitted nominal
values: ``model.save_fit``, ``model.read``, ``model.env_setup`` for the envs' ``model=``) and
``compare.compare`` (per-channel errors and the HTML report of ``softenvs compare``).
"""

from __future__ import annotations

from . import generic
from .generic import calibrate, diagnose

#: env id -> "module:class" of its adapter (imported on demand)
ADAPTERS = {
    "PaulSegment-v0": "softenvs.robots.paul_segment.loop:PaulAdapter",
    "TrunkArm-v0": "softenvs.robots.trunk_arm.loop:TrunkAdapter",
    "ScissorDTPM-v0": "softenvs.robots.scissor_dtpm.loop:DtpmAdapter",
}


def adapter_for(env_id: str):
    """The loop adapter of an environment id; ValueError if the env has none."""
    import importlib

    if env_id not in ADAPTERS:
        raise ValueError(f"no measurement-loop adapter for {env_id!r}; available: "
                         f"{sorted(ADAPTERS)}")
    mod, cls = ADAPTERS[env_id].split(":")
    try:
        module = importlib.import_module(mod)
    except ModuleNotFoundError as e:
        raise ValueError(f"the loop adapter of {env_id!r} is not available ({e})") from None
    return getattr(module, cls)()


__all__ = ["adapter_for", "calibrate", "diagnose", "generic", "ADAPTERS"]
