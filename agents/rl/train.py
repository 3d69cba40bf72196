"""Train and evaluate Stable-Baselines3 PPO and SAC on a softenvs reaching task.

``train(env_id, algo, total_timesteps, seed, logdir)`` trains on the quasi-static env (one step =
one command = one robot interaction; ``episode_steps`` commands per episode, the robot vented
at each reset) and writes into ``logdir``: ``{name}.zip`` (the SB3 model), ``{name}.json``
(provenance: env, algorithm, budget, seed, hyperparameters, the task's normalisation, versions,
date, wall time, the learning curve) and TensorBoard events under ``{name}_K/`` (K = 1, 2, ...
per rerun in the same logdir; the JSON names it). ``n_envs > 1`` steps that many copies of the
env in worker processes (SB3's ``SubprocVecEnv``, forkserver; copy i seeded ``seed + i``); the
budget still counts commands over all copies, and SAC takes one gradient step per command.
``curve_every`` evaluates the policy on fixed targets every that many commands (the learning
curve: commands sent vs. mean / median tip error and success rate). ``evaluate(policy, env_id,
targets)`` commands the policy (deterministic action) toward fixed goals on the noise-free env
and returns the errors (mm, or deg for FiberSPA-v0) and the env's success rate.
"""

from __future__ import annotations

import copy
import datetime as _dt
import functools
import json
import time
from pathlib import Path

import numpy as np

from ..common.base import _one_line  # the loaders' one-line error text
from .tasks import TASKS, RLTask, goal_stats, make_env, task_for

ALGOS = ("ppo", "sac")


def hyperparams(algo: str, total_timesteps: int, episode_steps: int) -> dict:
    """SB3 keyword arguments for small budgets (a few hundred to a few thousand commands).

    gamma is 0 for one-command episodes (each episode is a separate reach, nothing to bootstrap)
    and 0.9 otherwise; PPO collects rollouts of about min(256, N/4) steps, a divisor of N so
    that it sends exactly N commands (at least 16 steps: below that, or for a prime N, PPO
    rounds its last rollout up and the provenance's robot_interactions says by how much), with
    mini-batches dividing the rollout; SAC starts learning after min(100, N/5)
    random steps, one gradient step per command."""
    gamma = 0.0 if episode_steps == 1 else 0.9
    n = int(total_timesteps)
    if algo == "ppo":
        n_steps = _divisor(n, max(16, min(256, n // 4)))
        return dict(n_steps=n_steps, batch_size=min(n_steps, _divisor(n_steps, 64)),
                    n_epochs=10, learning_rate=3e-4, gamma=gamma, gae_lambda=0.95, ent_coef=0.0,
                    policy_kwargs=dict(net_arch=[64, 64]))
    if algo == "sac":
        return dict(learning_starts=int(max(10, min(100, n // 5))), batch_size=64,
                    buffer_size=max(n, 1000), learning_rate=1e-3, gamma=gamma, tau=0.02,
                    train_freq=1, gradient_steps=1, policy_kwargs=dict(net_arch=[64, 64]))
    raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")


def vec_hyperparams(algo: str, total_timesteps: int, episode_steps: int, n_envs: int) -> dict:
    """``hyperparams`` for ``n_envs`` copies: PPO's rollout of n_steps commands is split over
    the copies (n_steps // n_envs each, so a rollout still sends about as many commands, and
    the mini-batch divides it); SAC steps every copy once per call and takes n_envs gradient
    steps, one per command. One copy: exactly ``hyperparams``."""
    hp = hyperparams(algo, total_timesteps, episode_steps)
    if n_envs == 1:
        return hp
    if algo == "ppo":
        per = max(2, hp["n_steps"] // n_envs)
        hp["n_steps"] = per
        hp["batch_size"] = min(per * n_envs, _divisor(per * n_envs, 64))
    else:
        hp["gradient_steps"] = int(n_envs)
    return hp


def _divisor(n: int, at_most: int) -> int:
    """The largest divisor of n that is <= at_most, or at_most when that divisor is below a
    quarter of it (e.g. prime n)."""
    best = max(d for d in range(1, max(1, at_most) + 1) if n % d == 0)
    return best if best >= max(2, at_most // 4) else at_most


def _seeded_env(env_id: str, episode_steps: int, seed: int):
    """One copy of the RL env, its goal sampler, noise and action sampling seeded; Monitor
    records the episode returns SB3 logs (module level: a worker process builds it)."""
    from stable_baselines3.common.monitor import Monitor

    env = Monitor(make_env(env_id, episode_steps))
    env.reset(seed=int(seed))
    env.action_space.seed(int(seed))
    return env


def vec_env(env_id: str, episode_steps: int, n_envs: int, seed: int):
    """``n_envs`` seeded copies: in this process for one, else SubprocVecEnv (forkserver: a
    worker never inherits the caller's threads and their locks)."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    fns = [functools.partial(_seeded_env, env_id, episode_steps, int(seed) + i)
           for i in range(int(n_envs))]
    return DummyVecEnv(fns) if n_envs == 1 else SubprocVecEnv(fns, start_method="forkserver")


def _curve_callback(env_id: str, episode_steps: int, every: int, targets, seed: int):
    """An SB3 callback that evaluates the policy on ``targets`` every ``every`` commands (and
    at the end); ``.points``: [{"commands", "mean", "median", "success_rate", "unit"}]."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Curve(BaseCallback):
        def __init__(self):
            super().__init__()
            self.points, self._next = [], int(every)

        def _eval(self):
            res = evaluate(self.model, env_id, targets, episode_steps, seed=seed)
            self.points.append({"commands": int(self.num_timesteps), "mean": res["mean"],
                                "median": res["median"], "success_rate": res["success_rate"],
                                "unit": res["unit"]})

        def _on_step(self) -> bool:
            if self.num_timesteps >= self._next:
                self._eval()
                while self._next <= self.num_timesteps:
                    self._next += int(every)
            return True

        def _on_training_end(self) -> None:
            if not self.points or self.points[-1]["commands"] != self.num_timesteps:
                self._eval()

    return Curve()


def _versions() -> dict:
    import stable_baselines3
    import torch

    import softenvs

    return {"softenvs": str(getattr(softenvs, "__version__", "unknown")),
            "stable_baselines3": stable_baselines3.__version__, "torch": torch.__version__}


def run_name(env_id: str, algo: str, seed: int) -> str:
    return f"{algo}_{env_id.replace('-', '_')}_s{int(seed)}"


def train(env_id: str, algo: str = "ppo", total_timesteps: int = 1000, seed: int = 0,
          logdir: str | Path = "runs/rl", episode_steps: int = 1, verbose: int = 0,
          n_envs: int = 1, curve_every: int | None = None, curve_targets=None, **overrides):
    """Train ``algo`` ("ppo" | "sac") on ``env_id``'s reaching task for ``total_timesteps``
    commands; returns (model, path of the .zip). ``overrides`` replace hyperparameters.

    n_envs: env copies stepped in parallel worker processes. curve_every (commands) with
    curve_targets ((n, d) goals, env units): the learning curve, in the provenance JSON's
    ``curve`` and on ``model.curve_``."""
    import torch
    from stable_baselines3 import PPO, SAC

    task_for(env_id)  # unknown env -> ValueError before anything is built
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    if int(total_timesteps) < 1 or int(episode_steps) < 1:
        raise ValueError("total_timesteps and episode_steps must be >= 1")
    if not 1 <= int(n_envs) <= 256:
        raise ValueError(f"n_envs must be in [1, 256], got {n_envs!r}")
    if curve_every is not None and (int(curve_every) < 1 or curve_targets is None):
        raise ValueError("curve_every needs curve_targets and must be >= 1 (commands)")
    torch.set_num_threads(1)
    logdir = Path(logdir)
    logdir.mkdir(parents=True, exist_ok=True)
    hp = {**vec_hyperparams(algo, total_timesteps, episode_steps, int(n_envs)), **overrides}
    if n_envs == 1:
        env = make_env(env_id, episode_steps)
        env.reset(seed=int(seed))  # seeds the env's goal sampler and noise
        env.action_space.seed(int(seed))
    else:
        env = vec_env(env_id, episode_steps, int(n_envs), int(seed))
    cls = PPO if algo == "ppo" else SAC
    name = run_name(env_id, algo, seed)
    curve = None if curve_every is None else _curve_callback(
        env_id, episode_steps, int(curve_every), np.asarray(curve_targets, float), seed=0)
    t0 = time.time()
    try:
        model = cls("MlpPolicy", env, seed=int(seed), device="cpu", verbose=verbose,
                    tensorboard_log=str(logdir), **copy.deepcopy(hp))  # SB3 edits policy_kwargs
        model.learn(total_timesteps=int(total_timesteps), tb_log_name=name, progress_bar=False,
                    callback=curve)
    finally:
        wall = time.time() - t0
        env.close()  # the saved model and its provenance need no env
    model.curve_ = [] if curve is None else curve.points
    tb_dir = Path(model.logger.get_dir()).name  # {name}_K: SB3 numbers repeated runs
    path = logdir / f"{name}.zip"
    model.save(str(path))
    mu, sd, d0 = goal_stats(env_id)
    prov = {"env_id": env_id, "algo": algo, "total_timesteps": int(total_timesteps),
            "robot_interactions": int(model.num_timesteps), "seed": int(seed),
            "episode_steps": int(episode_steps), "step_mode": "quasistatic",
            "hyperparams": {k: v for k, v in hp.items()},
            "task": {"achieved": task_for(env_id).achieved, "goal_mu": list(mu),
                     "goal_sd": list(sd), "d0": d0, "unit": "m or rad (SI)"},
            "versions": _versions(), "date": _dt.datetime.now(_dt.timezone.utc).isoformat(),
            "wall_s": round(wall, 2), "policy": path.name,
            "tensorboard": tb_dir, "n_envs": int(n_envs), "curve": model.curve_}
    (logdir / f"{name}.json").write_text(json.dumps(prov, indent=2, default=str))
    return model, path


def serialized_entries(path: str | Path) -> list[str]:
    """The keys of an SB3 zip's ``data`` that SB3 would unpickle (``:serialized:`` entries)."""
    import zipfile

    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data").decode("utf-8"))
    except (zipfile.BadZipFile, KeyError, UnicodeDecodeError, ValueError, OSError) as exc:
        raise ValueError(f"{path}: not a Stable-Baselines3 zip ({_one_line(exc)})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: not a Stable-Baselines3 zip (its data is not a mapping)")
    return [k for k, v in data.items() if isinstance(v, dict) and ":serialized:" in v]


def load(path: str | Path):
    """An SB3 model saved by ``train``, loaded without unpickling anything from the zip.

    SB3 keeps some attributes (policy class, spaces, schedules, buffer classes, episode
    buffers) as cloudpickled ``:serialized:`` entries of the zip's ``data``. Each is replaced,
    through SB3's ``custom_objects``, by the same attribute of a fresh model built from the
    provenance JSON (algorithm, env, episode steps, hyperparameters), so SB3 unpickles none of
    them; an entry that a fresh model does not have refuses the file. The weights (``*.pth``)
    load with ``torch.load(weights_only=True)`` (SB3 2.x). Refusals: one-line ValueError."""
    import inspect
    import pickle

    from stable_baselines3 import PPO, SAC

    path = Path(path)
    meta = path.with_suffix(".json")
    if not path.exists() or not meta.exists():
        raise FileNotFoundError(f"{path}: needs the policy .zip and its provenance .json")
    try:
        prov = json.loads(meta.read_text())
        algo, env_id = prov["algo"], prov["env_id"]
        episode_steps = int(prov.get("episode_steps", 1))
        hp = dict(prov.get("hyperparams") or {})
    except (ValueError, KeyError, TypeError, AttributeError) as exc:
        raise ValueError(f"{meta}: not a train provenance file ({_one_line(exc)})") from None
    if algo not in ALGOS or env_id not in TASKS:
        raise ValueError(f"{meta}: algo {algo!r} / env_id {env_id!r} is not one that train writes")
    cls = PPO if algo == "ppo" else SAC
    accepted = set(inspect.signature(cls.__init__).parameters) - {"self", "policy", "env",
                                                                   "device", "_init_setup_model"}
    unknown = sorted(set(hp) - accepted)
    if unknown:
        raise ValueError(f"{meta}: {unknown[0]!r} is not a {cls.__name__} hyperparameter")
    serialized = serialized_entries(path)
    env = make_env(env_id, max(1, episode_steps))
    try:
        try:
            fresh = cls("MlpPolicy", env, device="cpu", **copy.deepcopy(hp))
        except (TypeError, ValueError, KeyError, AttributeError, AssertionError) as exc:
            raise ValueError(f"{meta}: cannot rebuild the {cls.__name__} model from its "
                             f"hyperparameters ({_one_line(exc)})") from None
        trusted = vars(fresh)
        for k in serialized:
            if k not in trusted:
                raise ValueError(f"{path}: refused: its entry {k!r} holds a pickled Python object "
                                 f"that a fresh {cls.__name__} does not have, so cannot be "
                                 "replaced without unpickling it")
        custom = {k: trusted[k] for k in serialized}
        try:
            return cls.load(str(path), device="cpu", custom_objects=custom)
        except (pickle.UnpicklingError, RuntimeError, ValueError, KeyError, TypeError,
                AssertionError, EOFError) as exc:
            raise ValueError(f"{path}: cannot load the policy ({_one_line(exc)})") from None
    finally:
        env.close()


def _rltask(env) -> RLTask:
    e = env
    while not isinstance(e, RLTask):
        e = e.env
    return e


def evaluate(policy, env_id: str, targets: np.ndarray, episode_steps: int = 1,
             seed: int = 0) -> dict:
    """Reach each target from rest with ``policy`` on the noise-free env.

    ``policy``: an SB3 model (deterministic ``predict``), a path to a ``train`` .zip, or a
    callable obs -> action (both in the RLTask's normalised units). Each target: reset (robot
    vented, seed ``seed + k``), the goal set to the target, ``episode_steps`` commands; the
    error after the last one. Returns {"errors" (n,) in "unit" (mm or deg), "mean", "median",
    "success_rate" (the env's own ``is_success``), "unit"}."""
    import torch

    torch.set_num_threads(1)
    if isinstance(policy, (str, Path)):
        policy = load(policy)
    from stable_baselines3.common.base_class import BaseAlgorithm

    if isinstance(policy, BaseAlgorithm):
        model = policy

        def policy(obs):  # noqa: F811 - the callable form of an SB3 model
            return model.predict(obs, deterministic=True)[0]
    task = task_for(env_id)
    env = make_env(env_id, episode_steps, noise=False)
    inner = _rltask(env)
    errs, succ = [], []
    for k, g in enumerate(np.asarray(targets, dtype=float)):
        env.reset(seed=int(seed) + k)
        obs = inner.set_goal(g)
        info = {}
        for _ in range(int(episode_steps)):
            a = np.clip(np.asarray(policy(obs), dtype=np.float32).reshape(-1), -1.0, 1.0)
            obs, _, _, _, info = env.step(a)
        errs.append(info["task_error"])
        succ.append(bool(info["is_success"]))
    env.close()
    scale = 1e3 if task.unit == "mm" else 180.0 / np.pi
    e = np.array(errs) * scale
    return {"errors": e, "mean": float(e.mean()), "median": float(np.median(e)),
            "success_rate": float(np.mean(succ)), "unit": task.unit}
