"""Environment registration (string entry points: nothing heavy is imported until make)."""

from __future__ import annotations

import gymnasium as gym

ENVS = {
    "SoftPneumatic2Seg-v0": ("softenvs.robots.pneumatic.env:SoftPneumaticEnv", {"n_segments": 2}),
    "SoftPneumatic1Seg-v0": ("softenvs.robots.pneumatic.env:SoftPneumaticEnv", {"n_segments": 1}),
    "PaulSegment-v0": ("softenvs.robots.paul_segment.env:PaulSegmentEnv", {}),
    "FiberSPA-v0": ("softenvs.robots.fiber_spa.env:FiberSPAEnv", {}),
    "TrunkArm-v0": ("softenvs.robots.trunk_arm.env:TrunkArmEnv", {}),
    "ScissorDTPM-v0": ("softenvs.robots.scissor_dtpm.env:ScissorDTPMEnv", {}),
}


def loop_robot(env_id: str):
    """The nominal robot spec that replay/compare/calibrate/diagnose use for ``env_id``.

    An env class joins the measurement loop by defining ``loop_robot(**env_kwargs)`` (a
    classmethod returning its RobotSpec); ValueError names the env otherwise.
    """
    import importlib

    if env_id not in ENVS:
        raise ValueError(f"unknown env {env_id!r}; choose one of {', '.join(loop_env_ids())}")
    entry, kwargs = ENVS[env_id]
    mod, name = entry.split(":")
    cls = getattr(importlib.import_module(mod), name)
    if not hasattr(cls, "loop_robot"):
        raise ValueError(f"{env_id} does not support replay/compare/calibrate/diagnose yet; "
                         f"choose one of {', '.join(loop_env_ids())}")
    return cls.loop_robot(**kwargs)


def loop_effect_defaults(env_id: str) -> dict:
    """Robot-specific effect parameters (e.g. a seed's measured values) that ``synth`` uses when
    an effect is named without parameters: the env class's ``loop_effect_defaults`` mapping."""
    import importlib

    mod, name = ENVS[env_id][0].split(":")
    return dict(getattr(getattr(importlib.import_module(mod), name), "loop_effect_defaults", {}))


def loop_env_ids() -> list[str]:
    """Env ids whose class defines ``loop_robot`` (imports the env modules)."""
    import importlib

    out = []
    for env_id, (entry, _) in ENVS.items():
        mod, name = entry.split(":")
        if hasattr(getattr(importlib.import_module(mod), name), "loop_robot"):
            out.append(env_id)
    return out


def register_envs() -> None:
    for env_id, (entry, kwargs) in ENVS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry, kwargs=kwargs, max_episode_steps=50)
