"""Environment registration (string entry points: nothing heavy is imported until make)."""

from __future__ import annotations

import gymnasium as gym

ENVS = {
    "SoftPneumatic2Seg-v0": ("softenvs.robots.pneumatic.env:SoftPneumaticEnv", {"n_segments": 2}),
    "SoftPneumatic1Seg-v0": ("softenvs.robots.pneumatic.env:SoftPneumaticEnv", {"n_segments": 1}),
}


def register_envs() -> None:
    for env_id, (entry, kwargs) in ENVS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry, kwargs=kwargs, max_episode_steps=50)
