"""Environment registration: one :class:`Robot` entry per env id (string entry points: nothing
heavy is imported until an entry is resolved or gym.make runs).

Each entry names what the rest of the package reads about the env: its class, its measurement-loop
adapter (softenvs.loop), its hardware backend (a softenvs.hw class, imported only on
``backend="hardware"``), the kind of rig it runs on (softenvs-hw) and its RL reaching task
(softenvs.agents.rl.tasks). A new robot is its folder under softenvs/robots/ plus one entry.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping

import gymnasium as gym


def resolve(entry: str) -> Any:
    """The object a ``"module:name"`` string names (imports the module)."""
    mod, _, name = entry.partition(":")
    if not mod or not name:
        raise ValueError(f"entry point {entry!r} is not 'module:name'")
    return getattr(importlib.import_module(mod), name)


@dataclass(frozen=True)
class Robot:
    """One env id's registration. ``env``/``loop``/``hardware``: "module:Class" of the env, its
    loop adapter and its hardware backend (None: none); ``rig_kind``: the softenvs-hw rig it
    runs on ("regulator": regulators + tracker; "paul", "dtpm", "trunk": the robot's own rig,
    also the alias of its data-collection protocol); ``rl_task``: the fields of
    softenvs.agents.rl.tasks.Task (None: no reaching task); ``command_unit``: the unit of a
    log's command columns (its sidecar's ``units.u`` must agree); ``ik_pipeline``:
    "module:Class" of the seed's learned-IK pipeline the RL benchmark compares with, or why
    there is none (``no_ik_pipeline``)."""

    env: str
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    loop: str | None = None
    hardware: str | None = None
    rig_kind: str | None = None
    rl_task: Mapping[str, Any] | None = None
    max_episode_steps: int = 50
    #: the robot kind (RobotSpec.kind) of its effects and the package holding them, one module
    #: per effect, imported on the kind's first registry lookup (softenvs.effects.base)
    effect_kind: str | None = None
    effect_package: str | None = None
    command_unit: str = "bar"
    ik_pipeline: str | None = None
    no_ik_pipeline: str | None = None

    def __post_init__(self):
        object.__setattr__(self, "kwargs", MappingProxyType(dict(self.kwargs)))
        if self.rl_task is not None:
            object.__setattr__(self, "rl_task", MappingProxyType(dict(self.rl_task)))

    def env_class(self) -> type:
        return resolve(self.env)

    def adapter_class(self) -> type | None:
        return None if self.loop is None else resolve(self.loop)

    def hardware_class(self) -> type | None:
        return None if self.hardware is None else resolve(self.hardware)


_PNEU = "softenvs.robots.pneumatic.env:SoftPneumaticEnv"
_PNEU_EFFECTS = {"effect_kind": "pneumatic", "effect_package": "softenvs.effects"}
_HW_REGULATOR = "softenvs.hw.backend:HardwareBackend"
_IK = "softenvs.agents.rl.ik:"

ENVS: dict[str, Robot] = {
    "SoftPneumatic2Seg-v0": Robot(_PNEU, {"n_segments": 2}, hardware=_HW_REGULATOR, rig_kind="regulator",
                                  rl_task={"achieved": "pos:7:10", "goal": (14, 17)},  # distal tip
                                  ik_pipeline=_IK + "Seed000SequenceIK", **_PNEU_EFFECTS),
    "SoftPneumatic1Seg-v0": Robot(_PNEU, {"n_segments": 1}, hardware=_HW_REGULATOR, rig_kind="regulator",
                                  rl_task={"achieved": "pos:0:3", "goal": (7, 10)},
                                  ik_pipeline=_IK + "Seed000SequenceIK", **_PNEU_EFFECTS),
    "PaulSegment-v0": Robot("softenvs.robots.paul_segment.env:PaulSegmentEnv",
                            loop="softenvs.robots.paul_segment.loop:PaulAdapter",
                            hardware="softenvs.hw.paul:PaulHardwareBackend", rig_kind="paul",
                            rl_task={"achieved": "pos:3:6", "goal": (6, 9), "ik_low": 0.0},
                            effect_kind="paul",
                            effect_package="softenvs.robots.paul_segment.effects",
                            command_unit="ms", ik_pipeline=_IK + "Seed001ReferenceGenerator"),
    "FiberSPA-v0": Robot("softenvs.robots.fiber_spa.env:FiberSPAEnv", hardware=_HW_REGULATOR,
                         rig_kind="regulator",
                         rl_task={"achieved": "axis:3", "goal": (7, 10), "error_key": "reward_angle",
                                  "unit": "deg"},
                         ik_pipeline=_IK + "Seed004Feedforward", **_PNEU_EFFECTS),
    "TrunkArm-v0": Robot("softenvs.robots.trunk_arm.env:TrunkArmEnv",
                         loop="softenvs.robots.trunk_arm.loop:TrunkAdapter",
                         hardware="softenvs.hw.trunk:TrunkHardwareBackend", rig_kind="trunk",
                         rl_task={"achieved": "pos:14:17", "goal": (33, 36)},  # end of segment 3
                         effect_kind="trunk", effect_package="softenvs.robots.trunk_arm.effects",
                         command_unit="kPa",
                         no_ik_pipeline="seed 003 learns proprioception (sensors -> "
                                        "configuration), not IK"),
    "ScissorDTPM-v0": Robot("softenvs.robots.scissor_dtpm.env:ScissorDTPMEnv",
                            loop="softenvs.robots.scissor_dtpm.loop:DtpmAdapter",
                            hardware="softenvs.hw.dtpm:DtpmHardwareBackend", rig_kind="dtpm",
                            rl_task={"achieved": "pos:0:2", "goal": (5, 7)},  # platform midpoint
                            effect_kind="dtpm",
                            effect_package="softenvs.robots.scissor_dtpm.effects",
                            command_unit="PWM", ik_pipeline=_IK + "Seed002LearnedKinematics"),
}


def robot(env_id: str) -> Robot:
    """The entry of ``env_id``; ValueError naming the known ids otherwise."""
    if env_id not in ENVS:
        raise ValueError(f"unknown env {env_id!r}; choose one of {', '.join(ENVS)}")
    return ENVS[env_id]


def hardware_for(env_id: str) -> str:
    """"module:Class" of the hardware backend of ``env_id`` (for envs/base.SoftRobotEnv on
    ``backend="hardware"``)."""
    r = robot(env_id)
    if r.hardware is None:
        raise ValueError(f"{env_id} has no hardware backend")
    return r.hardware


def adapter_class(env_id: str) -> type:
    """The loop adapter class of ``env_id`` (imports it); ValueError if it has none."""
    r = robot(env_id)
    if r.loop is None:
        raise ValueError(f"{env_id} has no measurement-loop adapter")
    return r.adapter_class()


def register(env_id: str, entry: Robot) -> None:
    """Add ``entry`` under ``env_id`` (ENVS and gymnasium's registry); ValueError if taken."""
    if env_id in ENVS:
        raise ValueError(f"{env_id!r} is already registered")
    ENVS[env_id] = entry
    _gym_register(env_id, entry)


def _gym_register(env_id: str, entry: Robot) -> None:
    if env_id not in gym.registry:
        gym.register(id=env_id, entry_point=entry.env, kwargs=dict(entry.kwargs),
                     max_episode_steps=entry.max_episode_steps)


def pneumatic_arms() -> dict[str, int]:
    """{env id: segments} of the entries that are the flagship's env class (SoftPneumaticEnv)
    with a given ``n_segments``: the arms the regulator rig and the seed-000 sweeps drive with
    one tracked tip per segment."""
    return {e: int(r.kwargs["n_segments"]) for e, r in ENVS.items()
            if r.env == _PNEU and "n_segments" in r.kwargs}


def log_units(env_id: str) -> dict[str, str]:
    """The units of a log's columns for ``env_id`` (empty for an unknown id)."""
    r = ENVS.get(env_id)
    return {} if r is None else {"t_s": "s", "u": r.command_unit, "positions": "mm"}


def loop_robot(env_id: str):
    """The nominal robot spec that replay/compare/calibrate/diagnose use for ``env_id``.

    An env class joins the measurement loop by defining ``loop_robot(**env_kwargs)`` (a
    classmethod returning its RobotSpec); ValueError names the env otherwise.
    """
    if env_id not in ENVS:
        raise ValueError(f"unknown env {env_id!r}; choose one of {', '.join(loop_env_ids())}")
    entry = ENVS[env_id]
    cls = entry.env_class()
    if not hasattr(cls, "loop_robot"):
        raise ValueError(f"{env_id} does not support replay/compare/calibrate/diagnose yet; "
                         f"choose one of {', '.join(loop_env_ids())}")
    return cls.loop_robot(**entry.kwargs)


def loop_effect_defaults(env_id: str) -> dict:
    """Robot-specific effect parameters (e.g. a seed's measured values) that ``synth`` uses when
    an effect is named without parameters: the env class's ``loop_effect_defaults`` mapping."""
    return dict(getattr(robot(env_id).env_class(), "loop_effect_defaults", {}))


def loop_env_ids() -> list[str]:
    """Env ids whose class defines ``loop_robot`` (imports the env modules)."""
    return [env_id for env_id, entry in ENVS.items() if hasattr(entry.env_class(), "loop_robot")]


def register_envs() -> None:
    """Register every entry of ENVS with gymnasium (string entry points, nothing imported)."""
    for env_id, entry in ENVS.items():
        _gym_register(env_id, entry)


__all__ = ["Robot", "ENVS", "resolve", "robot", "hardware_for", "adapter_class", "register",
           "register_envs", "loop_robot", "loop_effect_defaults", "loop_env_ids",
           "pneumatic_arms", "log_units"]
