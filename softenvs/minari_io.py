"""Canonical logs <-> Minari datasets (offline RL): ``export_log``, ``read_log``, and
``export_rollouts`` (env rollouts, the env's own transitions).

It lives in softenvs, not agents/, because it converts any canonical log (``softenvs.logs``,
simulated or recorded) using only the env's spaces; no learner is involved.

An exported dataset (Minari "arrow" format, stored under ``root``, else
``$MINARI_DATASETS_PATH``, else ``~/.minari/datasets``; nothing is downloaded) holds one step per
log sample, episodes of ``commands_per_episode`` consecutive command holds (default 50, the env's
``max_episode_steps``):

- ``actions`` (T, nu) float32, bar: the command of each sample (the env's action space);
- ``observations`` (T+1, 7 n_tips + 3) in the env's layout: per tip position (m, base sensor
  frame) and orientation quaternion (w, x, y, z), then the goal (m). Logs carry no orientations:
  the quaternion slots hold (1, 0, 0, 0). The goal is the settled distal position of the current
  command (its hold's last sample: a hindsight goal). observations[0] is the sample before the
  episode (the log's first sample for the first episode);
- ``rewards``: the env's reward, -|distal - goal| (m); ``terminations`` all False (the env never
  terminates); ``truncations`` True on each episode's last step;
- ``infos`` (T+1): ``time_s`` (s, as (T+1, 1)), ``commanded_pressure_bar`` (nu,) and ``position_mm``
  (n_tips, 3): the log's float64 values unchanged, from which ``read_log`` rebuilds the log
  exactly (times s, commands bar, positions mm); the log's sidecar metadata and roles go in the
  dataset metadata (``softenvs_log``).
"""

from __future__ import annotations

import json
import os
import re
import warnings
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .logs import Log

COMMANDS_PER_EPISODE = 50


class MinariIOError(ValueError):
    """A dataset that cannot be written or read; the message says which and why, in one line."""


_ID_PART = r"[A-Za-z0-9_][A-Za-z0-9_-]*"
DATASET_ID_RE = re.compile(rf"(?:{_ID_PART}/)*{_ID_PART}-v[0-9]+")


def check_dataset_id(dataset_id: str) -> str:
    """``dataset_id`` if it has Minari's ``namespace/name-vN`` form (letters, digits, ``_`` and
    ``-`` per part, parts joined by ``/``); else MinariIOError: no ``..``, no absolute path, no
    other separator, so a dataset never lands outside its root."""
    if not isinstance(dataset_id, str) or not DATASET_ID_RE.fullmatch(dataset_id):
        raise MinariIOError(f"dataset id {dataset_id!r} must look like namespace/name-v0 "
                            "(letters, digits, _ and - in each part; no '..', no absolute path)")
    return dataset_id


def dataset_dir(dataset_id: str, root=None) -> Path:
    """Where ``dataset_id`` lives under ``root`` (else $MINARI_DATASETS_PATH, else
    ~/.minari/datasets); creates nothing."""
    base = root if root is not None else os.environ.get("MINARI_DATASETS_PATH")
    base = Path(base).expanduser() if base else Path("~/.minari/datasets").expanduser()
    return base.resolve() / check_dataset_id(dataset_id)


def check_dataset_target(dataset_id: str, root=None, overwrite: bool = False) -> Path:
    """Pre-flight of a dataset export: the id's form, the dataset absent (or, with
    ``overwrite``, a Minari dataset that may be replaced) and its nearest existing parent a
    writable directory. Returns the dataset directory; MinariIOError otherwise."""
    dest = dataset_dir(dataset_id, root)
    if dest.exists():
        if not overwrite:
            raise MinariIOError(f"Minari dataset {dataset_id!r} already exists at {dest}; pass "
                                "--force to replace it")
        if not (dest / "data" / "metadata.json").is_file():
            raise MinariIOError(f"{dest} exists and is not a Minari dataset; not replacing it")
    up = dest.parent
    while not up.exists():
        up = up.parent
    if not up.is_dir() or not os.access(up, os.W_OK | os.X_OK):
        raise MinariIOError(f"cannot write Minari dataset {dataset_id!r}: {up} is not a "
                            "writable directory")
    return dest


def _create(dataset_id: str, root, overwrite: bool, make):
    """Run ``make()`` (which creates ``dataset_id`` under the current MINARI_DATASETS_PATH) in a
    hidden scratch root beside the dataset, then rename the finished dataset into place (an
    existing one, with ``overwrite``, is replaced only then): a crash leaves the old dataset
    or none. Returns the dataset opened at its place."""
    import shutil
    import tempfile

    import minari
    from minari.dataset.minari_dataset import parse_dataset_id
    from minari.namespace import create_namespace, list_local_namespaces

    dest = check_dataset_target(dataset_id, root, overwrite)
    base = dest.parents[len(Path(dataset_id).parts) - 1]
    base.mkdir(parents=True, exist_ok=True)
    scratch = Path(tempfile.mkdtemp(prefix=".softenvs-export-", dir=base))  # hidden from Minari
    try:
        with _root(scratch):
            make()
        with _root(base):
            ns = parse_dataset_id(dataset_id)[0]
            if ns is not None and ns not in list_local_namespaces():
                create_namespace(ns)
        dest.parent.mkdir(parents=True, exist_ok=True)
        if dest.exists():
            os.rename(dest, scratch / ".replaced")
        os.rename(scratch / dataset_id, dest)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return minari.MinariDataset(dest / "data")


@contextmanager
def _root(root):
    """Point Minari at ``root`` (a local directory) for the block."""
    if root is None:
        yield
        return
    prev = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(Path(root).expanduser().resolve())
    try:
        yield
    finally:
        if prev is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = prev


def _env_spaces(env_id: str, log: Log):
    import gymnasium as gym

    import softenvs  # noqa: F401  (registers the envs)

    try:
        env = gym.make(env_id)
    except Exception as e:  # gymnasium raises several types for unknown ids
        raise MinariIOError(f"env {env_id!r}: {e}") from None
    obs_sp, act_sp = env.observation_space, env.action_space
    env.close()
    n_tips = len(log.roles)
    if obs_sp.shape != (7 * n_tips + 3,):
        raise MinariIOError(f"env {env_id!r} observes {obs_sp.shape}, not the (7 x {n_tips} tips "
                            f"+ 3,) layout of positions, quaternions and a goal this log maps to")
    if act_sp.shape != (log.u.shape[1],):
        raise MinariIOError(f"env {env_id!r} takes {act_sp.shape[0]} commands; the log has "
                            f"{log.u.shape[1]}")
    return obs_sp, act_sp


def _episodes(log: Log, commands_per_episode: int) -> list[np.ndarray]:
    """Row indices of each episode: runs of ``commands_per_episode`` command holds."""
    cmd = log.command_index()
    ep = cmd // int(commands_per_episode)
    return [np.flatnonzero(ep == e) for e in np.unique(ep)]


def export_log(log: Log, dataset_id: str, env_id: str | None = None, root=None,
               commands_per_episode: int = COMMANDS_PER_EPISODE, description: str | None = None,
               overwrite: bool = False):
    """Write ``log`` as the Minari dataset ``dataset_id`` (``namespace/name-vN``, layout in the
    module docstring) for env ``env_id`` (default: the log's ``meta["env"]``) under ``root``;
    returns the ``minari.MinariDataset``. An existing dataset id is an error unless
    ``overwrite`` (then it is replaced once the new one is complete)."""
    import minari
    from minari.data_collector import EpisodeBuffer

    check_dataset_target(dataset_id, root, overwrite)
    env_id = env_id or log.meta.get("env")
    if not env_id:
        raise MinariIOError("the log names no env; pass env_id")
    if commands_per_episode < 1:
        raise MinariIOError(f"commands_per_episode must be >= 1, got {commands_per_episode}")
    if len(log) < 1:
        raise MinariIOError("the log is empty")
    obs_sp, act_sp = _env_spaces(env_id, log)
    P = log.positions()  # (N, n_tips, 3) mm
    N, n_tips = P.shape[:2]
    cmd = log.command_index()
    settled = np.searchsorted(cmd, cmd, side="right") - 1  # last row of each row's hold
    goal_m = P[settled, -1] / 1e3
    obs = np.concatenate([np.concatenate([P[:, i] / 1e3, np.tile([1.0, 0, 0, 0], (N, 1))],
                                         axis=1) for i in range(n_tips)] + [goal_m], axis=1)
    lo, hi = act_sp.low.astype(float), act_sp.high.astype(float)
    if np.any(log.u < lo - 1e-9) or np.any(log.u > hi + 1e-9):
        raise MinariIOError(f"log commands outside the env's action space [{lo.min():g}, "
                            f"{hi.max():g}] bar")
    reward = -np.linalg.norm(P[:, -1] / 1e3 - goal_m, axis=1)
    buffers = []
    for e, rows in enumerate(_episodes(log, commands_per_episode)):
        first = np.r_[max(rows[0] - 1, 0), rows]  # observation 0: the sample before
        T = len(rows)
        buffers.append(EpisodeBuffer(
            id=e, observations=obs[first], actions=log.u[rows].astype(np.float32),
            rewards=reward[rows], terminations=np.zeros(T, bool),
            truncations=np.r_[np.zeros(T - 1, bool), True],
            infos={"time_s": log.t[first].astype(float)[:, None],  # (T+1, 1): Minari 0.5
                   # cannot decode 1-D info arrays
                   "commanded_pressure_bar": log.u[first].astype(float),
                   "position_mm": P[first].astype(float)}))
    meta = {"meta": log.meta, "roles": log.roles, "commands_per_episode": commands_per_episode}

    def make():
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*highly recommended", category=UserWarning)
            try:
                ds = minari.create_dataset_from_buffers(
                    dataset_id, buffers, env=env_id, eval_env=env_id,
                    algorithm_name="softenvs log export",
                    description=description or (
                        f"softenvs log ({log.meta.get('source', 'unknown source')}): one step per "
                        "sample, positions in m, quaternions not measured (1, 0, 0, 0), hindsight "
                        "goal = settled distal position of the command; exact values in infos"),
                    data_format="arrow")
            except (ValueError, AssertionError) as e:
                raise MinariIOError(f"cannot create Minari dataset {dataset_id!r}: {e}") from None
            ds.storage.update_metadata({"softenvs_log": json.dumps(meta)})

    return _create(dataset_id, root, overwrite, make)


def export_rollouts(env_id: str, dataset_id: str, n_episodes: int, policy=None, root=None,
                    seed: int = 0, max_episode_steps: int | None = None, env_kwargs=None):
    """Roll ``policy`` (obs -> action; default uniform random actions, seeded) out in
    ``gym.make(env_id, **env_kwargs)`` for ``n_episodes`` episodes (episode e reset with seed
    ``seed + e``, recorded as the episode's seed) and write them as the Minari dataset
    ``dataset_id`` under ``root``: the env's observations, actions, rewards, terminations and
    truncations as returned, infos ``time_s`` (s, (T+1, 1)), ``commanded_pressure_bar`` and
    ``applied_pressure_bar`` (bar). Returns the ``minari.MinariDataset``."""
    import gymnasium as gym
    import minari
    from minari.data_collector import EpisodeBuffer

    import softenvs  # noqa: F401  (registers the envs)

    check_dataset_target(dataset_id, root)
    if n_episodes < 1:
        raise MinariIOError(f"n_episodes must be >= 1, got {n_episodes}")
    kw = dict(env_kwargs or {})
    if max_episode_steps is not None:
        kw["max_episode_steps"] = int(max_episode_steps)
    try:
        env = gym.make(env_id, **kw)
    except Exception as e:  # gymnasium raises several types for unknown ids
        raise MinariIOError(f"env {env_id!r}: {e}") from None
    env.action_space.seed(seed)
    act = policy or (lambda obs: env.action_space.sample())
    keys = ("commanded_pressure_bar", "applied_pressure_bar")
    buffers = []
    for e in range(n_episodes):
        obs, info = env.reset(seed=seed + e)
        O, A, R, TE, TR = [obs], [], [], [], []
        I = {"time_s": [[info["time_s"]]], **{k: [info[k]] for k in keys}}
        done = False
        while not done:
            a = np.asarray(act(obs), env.action_space.dtype)
            obs, r, term, trunc, info = env.step(a)
            O.append(obs)
            A.append(a)
            R.append(r)
            TE.append(term)
            TR.append(trunc)
            I["time_s"].append([info["time_s"]])
            for k in keys:
                I[k].append(info[k])
            done = term or trunc
        buffers.append(EpisodeBuffer(id=e, seed=seed + e, observations=np.array(O),
                                     actions=np.array(A), rewards=np.array(R, float),
                                     terminations=np.array(TE), truncations=np.array(TR),
                                     infos={k: np.array(v, float) for k, v in I.items()}))
    env.close()

    def make():
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*highly recommended", category=UserWarning)
            try:
                minari.create_dataset_from_buffers(
                    dataset_id, buffers, env=env_id, eval_env=env_id,
                    algorithm_name="softenvs rollout" + ("" if policy else " (uniform random)"),
                    description=f"{n_episodes} rollouts of {env_id}, reset seeds {seed}..",
                    data_format="arrow")
            except (ValueError, AssertionError) as e:
                raise MinariIOError(f"cannot create Minari dataset {dataset_id!r}: {e}") from None

    return _create(dataset_id, root, False, make)


def load_dataset(dataset_id: str, root=None):
    """``minari.load_dataset`` under ``root`` (no download), or a dataset directory (an absolute
    or ./~ path holding Minari's ``data/``)."""
    import minari

    p = Path(str(dataset_id)).expanduser()
    if root is None and (p / "data").is_dir():
        return minari.MinariDataset(p / "data")
    if root is None and (p.is_absolute() or str(dataset_id).startswith((".", "~"))):
        raise MinariIOError(f"no Minari dataset at {p} (no {p / 'data'} directory)")
    with _root(root):
        from minari.storage import get_dataset_path

        where = get_dataset_path(str(dataset_id))
        try:
            return minari.load_dataset(str(dataset_id), download=False)
        except (FileNotFoundError, ValueError) as e:
            raise MinariIOError(f"no Minari dataset {dataset_id!r} at {where} "
                                f"({type(e).__name__})") from None


def read_log(dataset_id: str, root=None) -> Log:
    """The canonical log exported into ``dataset_id`` (times s, commands bar, positions mm,
    sidecar metadata), in episode order."""
    ds = load_dataset(dataset_id, root)
    raw = ds.storage.metadata.get("softenvs_log")
    if raw is None:
        raise MinariIOError(f"Minari dataset {dataset_id!r} was not exported from a softenvs log "
                            "(no softenvs_log metadata)")
    meta = json.loads(raw)
    t, u, pos = [], [], []
    for ep in ds.iterate_episodes():
        info = ep.infos
        t.append(info["time_s"][1:, 0])
        u.append(info["commanded_pressure_bar"][1:])
        pos.append(info["position_mm"][1:])
    P = np.concatenate(pos)
    return Log(np.concatenate(t), np.concatenate(u),
               {r: P[:, i].copy() for i, r in enumerate(meta["roles"])}, dict(meta["meta"]))


def cli_export_minari(a) -> None:
    """``softenvs export-minari LOG --env ID --dataset-id NAME [--root DIR]
    [--commands-per-episode N] [--force]``: write a canonical log as a Minari dataset."""
    from .logs import load_log

    dest = check_dataset_target(a.dataset_id, a.root, a.force)  # before any work
    log = load_log(a.log)
    ds = export_log(log, a.dataset_id, a.env, a.root, a.commands_per_episode, overwrite=a.force)
    print(f"wrote Minari dataset {a.dataset_id} ({ds.total_episodes} episodes, "
          f"{ds.total_steps} steps) at {dest}")


def add_cli(sub) -> None:
    """Register ``export-minari`` on the softenvs CLI's subparsers."""
    import argparse

    p = sub.add_parser("export-minari", help="write a log as a Minari dataset (offline RL)",
                       description="write a log as a Minari dataset in the env's spaces "
                                   "(pip install 'softenvs[minari]')",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog="example:\n  softenvs export-minari log.csv --dataset-id "
                              "softenvs/mylog-v0")
    p.add_argument("log", help="canonical log (CSV + JSON sidecar) to export")
    p.add_argument("--env", default=None, help="env id (default: the log's env)")
    p.add_argument("--dataset-id", required=True, help="e.g. softenvs/mylog-v0")
    p.add_argument("--root", default=None, help="datasets directory (default: "
                   "$MINARI_DATASETS_PATH or ~/.minari/datasets)")
    p.add_argument("--commands-per-episode", type=int, default=COMMANDS_PER_EPISODE,
                   help=f"commands (env steps) per episode (default: {COMMANDS_PER_EPISODE})")
    p.add_argument("--force", action="store_true", help="overwrite existing output files (an "
                   "existing dataset of this id is replaced once the new one is complete)")
    p.set_defaults(fn=cli_export_minari)


__all__ = ["export_log", "export_rollouts", "read_log", "load_dataset", "MinariIOError", "COMMANDS_PER_EPISODE",
           "check_dataset_id", "check_dataset_target", "dataset_dir"]
