"""The reaching task of every softenvs env, in the form an RL learner wants.

Each env's own task is unchanged (its reward is minus the tip's distance to a reachable goal it
samples from its nominal model at reset; FiberSPA-v0's is the angle between the tip axis and a
goal direction). ``TASKS`` says, per env, where the achieved quantity and the goal sit in the
observation, its unit and the env's reward key. ``RLTask`` wraps the env for Stable-Baselines3:

- observation: ``[(achieved - mu) / sd, (goal - mu) / sd]`` with mu, sd the per-coordinate mean
  and spread of the env's goal distribution (``goal_stats``: 256 seeded resets, which sample a
  goal from the nominal model and send no command, so they cost no robot interaction);
- reward: the env's reward divided by ``d0``, the mean distance between two random goals (so a
  random command scores about -1 and the target 0);
- action: the env's box rescaled to [-1, 1] (gymnasium's RescaleAction, outside this class).

``info["task_error"]`` carries the env's error in SI (m, or rad for FiberSPA-v0). Each env's
Task fields are its softenvs.registration entry's ``rl_task``.
"""

from __future__ import annotations

from collections.abc import Mapping
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache

import gymnasium as gym
import numpy as np

from softenvs.registration import ENVS

from softenvs.registration import ENVS


@dataclass(frozen=True)
class Task:
    """Where a task lives in an env's observation. ``achieved``: "pos:a:b" (obs[a:b], m) or
    "axis:a" (the tip axis of the quaternion obs[a:a+4]); ``goal``: the goal slice (a, b);
    ``error_key``: the info key of minus the error; ``unit``: "mm" or "deg" for reports;
    ``ik_low``: the lower end of the learned-IK log's commands in [-1, 1] action units
    (PaulSegment-v0's negative valve times only vent a bladder that a reset already vented)."""

    achieved: str
    goal: tuple[int, int]
    error_key: str = "reward_distance"
    unit: str = "mm"
    ik_low: float = -1.0


class _Tasks(Mapping):
    """env id -> its Task: the ``rl_task`` of every softenvs.registration entry that has one
    (read live, so a newly registered robot is here too)."""

    def __getitem__(self, env_id: str) -> Task:
        entry = ENVS.get(env_id)
        if entry is None or entry.rl_task is None:
            raise KeyError(env_id)
        return Task(**entry.rl_task)

    def __iter__(self):
        return iter([env_id for env_id, entry in ENVS.items() if entry.rl_task is not None])

    def __len__(self) -> int:
        return sum(1 for _ in self)


TASKS: Mapping[str, Task] = _Tasks()


def task_for(env_id: str) -> Task:
    if env_id not in TASKS:
        raise ValueError(f"no reaching task for {env_id!r}; choose one of {', '.join(TASKS)}")
    return TASKS[env_id]


def achieved(task: Task, obs: np.ndarray) -> np.ndarray:
    """The achieved task quantity (m, or a unit vector) in a raw observation."""
    kind, *idx = task.achieved.split(":")
    if kind == "pos":
        return np.asarray(obs[int(idx[0]):int(idx[1])], dtype=float)
    w, x, y, z = obs[int(idx[0]):int(idx[0]) + 4]
    # third column of the rotation matrix of the unit quaternion (w, x, y, z)
    return np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])


def make_raw(env_id: str, max_episode_steps: int, noise: bool = True, **kwargs) -> gym.Env:
    """The env in quasi-static mode with its TimeLimit set to ``max_episode_steps``."""
    import softenvs  # noqa: F401  (registers the envs)

    return gym.make(env_id, step_mode="quasistatic", noise=noise,
                    max_episode_steps=int(max_episode_steps), **kwargs)


@lru_cache(maxsize=None)
def goal_stats(env_id: str, n: int = 256, seed: int = 10 ** 6) -> tuple:
    """(mu, sd, d0) of the env's goal distribution from n seeded resets (no command sent):
    per-coordinate mean and spread (spread floored at 5 % of the largest, for flat directions)
    and the mean distance between two goals, in the goal's SI unit."""
    task = task_for(env_id)
    env = make_raw(env_id, 1, noise=False)
    a, b = task.goal
    G = np.array([env.reset(seed=seed + k)[0][a:b] for k in range(n)])
    env.close()
    mu, sd = G.mean(axis=0), G.std(axis=0)
    sd = np.maximum(sd, 0.05 * sd.max())
    d0 = float(np.mean(np.linalg.norm(G[: n // 2] - G[n // 2: 2 * (n // 2)], axis=1)))
    return tuple(mu), tuple(sd), d0


class RLTask(gym.Wrapper):
    """Normalised goal-conditioned view of a softenvs reaching task (module docstring)."""

    def __init__(self, env: gym.Env, env_id: str):
        super().__init__(env)
        self.task = task_for(env_id)
        mu, sd, d0 = goal_stats(env_id)
        self.mu, self.sd, self.d0 = np.array(mu), np.array(sd), float(d0)
        d = len(self.mu)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (2 * d,), np.float32)
        self._raw = None

    def _obs(self, raw: np.ndarray) -> np.ndarray:
        self._raw = np.asarray(raw, dtype=float)
        a, b = self.task.goal
        ach = achieved(self.task, raw)
        return np.concatenate([(ach - self.mu) / self.sd,
                               (raw[a:b] - self.mu) / self.sd]).astype(np.float32)

    def reset(self, **kwargs):
        raw, info = self.env.reset(**kwargs)
        info["task_error"] = -float(info[self.task.error_key])
        return self._obs(raw), info

    def step(self, action):
        raw, r, term, trunc, info = self.env.step(action)
        info["task_error"] = -float(info[self.task.error_key])
        return self._obs(raw), float(r) / self.d0, term, trunc, info

    def set_goal(self, goal) -> np.ndarray:
        """Replace the current goal (after a reset) and return the new observation."""
        g = np.asarray(goal, dtype=float)
        self.env.unwrapped.goal = g.copy()
        raw = self._raw.copy()
        a, b = self.task.goal
        raw[a:b] = g
        return self._obs(raw)


def make_env(env_id: str, episode_steps: int = 1, noise: bool = True, **kwargs) -> gym.Env:
    """The RL view of ``env_id``: quasi-static, ``episode_steps`` commands per episode,
    normalised observation and reward, actions in [-1, 1]."""
    from gymnasium.wrappers import RescaleAction

    raw = make_raw(env_id, episode_steps, noise=noise, **kwargs)
    return RescaleAction(RLTask(raw, env_id), -1.0, 1.0)


def make_targets(env_id: str, n: int, seed: int) -> np.ndarray:
    """(n, d) reachable goals (env units: m, or unit vectors) from the env's own sampler, seeded
    resets seed .. seed + n - 1 (no command sent)."""
    env = make_raw(env_id, 1, noise=False)
    a, b = task_for(env_id).goal
    G = np.array([env.reset(seed=int(seed) + k)[0][a:b] for k in range(int(n))])
    env.close()
    return G
